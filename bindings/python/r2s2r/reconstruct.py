"""Real2Sim: replicas of observed scenes (ConvONet + MISE, retrieval, hull, ground truth),
ConvONet training samples, and inside tests.

The geometry (normalization, MISE, isosurface, placement, decomposition, metrics) runs in
Rust with the GIL released; a torch ConvONet answers MISE's batched occupancy queries.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np

from r2s2r import _r2s2r

METHODS = ("convonet", "retrieval", "gt", "hull")


def repo_root() -> Path:
    """The checkout this package was installed from (``maturin develop``)."""
    return Path(__file__).resolve().parents[3]


def default_checkpoint() -> Path:
    """The shipped ConvONet checkpoint, ``scenes/models/convonet.pt``."""
    return repo_root() / "scenes" / "models" / "convonet.pt"


def import_agents():
    """Make the checkout's ``agents`` package (the torch side) importable."""
    try:
        import agents  # noqa: F401
    except ImportError:
        sys.path.insert(0, str(repo_root()))


def _agents():
    import_agents()
    import agents.convonet.occupancy as occupancy

    return occupancy


def occupancy_model(checkpoint: str | os.PathLike | None = None, threads: int | None = 1):
    """The ConvONet of ``checkpoint`` (default: the shipped one) as an ``encode``/``decode`` model,
    on ``threads`` torch threads (default 1: on shared cores more threads ran slower)."""
    occ = _agents()
    path = Path(checkpoint) if checkpoint is not None else default_checkpoint()
    if not path.exists():
        raise FileNotFoundError(f"{path}: no ConvONet checkpoint (train one with `r2s2r train convonet`)")
    return occ.ConvONetOccupancy(occ.load(path), threads=threads)


def reconstruct(
    scene: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    method: str = "convonet",
    observation: str | os.PathLike | None = None,
    model=None,
    checkpoint: str | os.PathLike | None = None,
    train_scenes: str | os.PathLike | None = None,
    per_category: int = 8,
    upsampling_steps: int = 2,
    threshold: float = 0.2,
    cache_dir: str | os.PathLike | None = None,
    metrics_points: int = 0,
    noise: str = "kinect",
    level: float = 1.0,
    seed: int = 0,
) -> dict:
    """Build the replica of ``scene`` (Algorithm 1) and write it to ``out_dir`` in the scene format.

    ``observation`` is an ``.npz`` from ``r2s2r observe`` of that scene; without it the scene
    is observed here (default rig, ``noise``, ``level``, ``seed``). ``method`` is one of
    ``convonet`` (``model``, or the ConvONet of ``checkpoint``, default the shipped one),
    ``retrieval`` (database: the objects of ``train_scenes``, or ``per_category`` train-split
    objects per category), ``gt`` or ``hull``. With ``metrics_points`` > 0 each object is
    scored against the ground truth. Returns the summary (replica path, notes, per object).
    """
    if method not in METHODS:
        raise ValueError(f"method: unknown value {method!r} (expected one of {', '.join(METHODS)})")
    if method == "convonet" and model is None:
        model = occupancy_model(checkpoint)
    text = _r2s2r.reconstruct(
        os.fspath(scene),
        None if observation is None else os.fspath(observation),
        method,
        os.fspath(out_dir),
        model=model,
        train_scenes=None if train_scenes is None else os.fspath(train_scenes),
        per_category=int(per_category),
        upsampling_steps=int(upsampling_steps),
        threshold=float(threshold),
        cache_dir=None if cache_dir is None else os.fspath(cache_dir),
        metrics_points=int(metrics_points),
        noise=noise,
        level=float(level),
        seed=int(seed),
    )
    return json.loads(text)


def training_samples(
    scenes: str | os.PathLike,
    *,
    noise: str = "kinect",
    level: float = 1.0,
    seed: int = 0,
    cloud_points: int = 3000,
    query_points: int = 4096,
) -> dict:
    """ConvONet samples of every object in the scenes of directory ``scenes``: ``clouds``
    (S, cloud_points, 3), ``points`` (S, query_points, 3) float32 in each object's normalized
    frame (the first half uniform in the padded cube, the rest near the surface), ``occupancy``
    (S, query_points) bool, ``categories``."""
    return _r2s2r.training_samples(
        os.fspath(scenes), noise, float(level), int(seed), int(cloud_points), int(query_points)
    )


def mesh_contains(mesh: str | os.PathLike, points) -> np.ndarray:
    """Which of ``points`` (N, 3), metres, lie inside the closed mesh file ``mesh``."""
    return _r2s2r.mesh_contains(os.fspath(mesh), np.ascontiguousarray(points, dtype=np.float64))


def show_replica(
    scene: str | os.PathLike, replica: str | os.PathLike, out: str | os.PathLike, *, width: int = 360, height: int = 270
) -> None:
    """Draw ``scene`` above its ``replica`` (oblique and top views each) into the PNG ``out``."""
    _r2s2r.show_replica(os.fspath(scene), os.fspath(replica), os.fspath(out), int(width), int(height))
