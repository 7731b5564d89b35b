"""Real2Sim: replicas of observed scenes (ConvONet + MISE, retrieval, hull, ground truth),
ConvONet training samples, and inside tests.

The geometry (normalization, MISE, isosurface, placement, decomposition, metrics) runs in
Rust with the GIL released; a torch ConvONet answers MISE's batched occupancy queries.
"""

from __future__ import annotations

import os
from importlib.metadata import entry_points
from typing import Protocol

import numpy as np

from r2s2r import _r2s2r
from r2s2r._r2s2r import RECONSTRUCT_METHODS, REPLICA_PICTURE_SIZE, RetrievalSource
from r2s2r.sensing import observe_params

#: The reconstruction methods, by the names the core accepts.
METHODS = tuple(RECONSTRUCT_METHODS)


class OccupancyModel(Protocol):
    """What ``method="convonet"`` needs of a network: MISE calls ``encode`` once per object with
    its normalized cloud ((N, 3) float32, Algorithm 2's unit cube), then ``decode`` with batches
    of query points ((M, 3) float32) and takes their occupancy logits ((M,) float32)."""

    def encode(self, cloud: np.ndarray) -> None: ...

    def decode(self, points: np.ndarray) -> np.ndarray: ...


#: Entry-point group of named occupancy models: ``name = "module:factory"``, where
#: ``factory(checkpoint: str | None) -> OccupancyModel`` (``r2s2r-agents`` registers ``convonet``).
OCCUPANCY_ENTRY_POINTS = "r2s2r.occupancy"


def occupancy_model(checkpoint: str | os.PathLike | None = None, name: str = "convonet") -> OccupancyModel:
    """The registered occupancy model ``name`` loaded from ``checkpoint`` (default: its shipped one)."""
    found = {ep.name: ep for ep in entry_points(group=OCCUPANCY_ENTRY_POINTS)}
    if name not in found:
        raise ValueError(
            f"method {name}: no occupancy model {name!r} is installed (entry points {OCCUPANCY_ENTRY_POINTS}: "
            f"{sorted(found) or 'none'}); pip install r2s2r-agents, or pass model= an object with encode/decode"
        )
    return found[name].load()(None if checkpoint is None else os.fspath(checkpoint))


def reconstruct(
    scene: str | os.PathLike,
    out_dir: str | os.PathLike,
    *,
    method: str = "convonet",
    observation: str | os.PathLike | None = None,
    model: OccupancyModel | None = None,
    checkpoint: str | os.PathLike | None = None,
    train_scenes: str | os.PathLike | None = None,
    per_category: int | None = None,
    upsampling_steps: int | None = None,
    threshold: float | None = None,
    cache_dir: str | os.PathLike | None = None,
    metrics_points: int = 0,
    noise: str = "kinect",
    level: float = 1.0,
    seed: int = 0,
    allow_fallback: bool = False,
) -> dict:
    """Build the replica of ``scene`` (Algorithm 1) and write it to ``out_dir`` in the scene format.

    ``observation`` is an ``.npz`` from ``r2s2r observe`` of that scene; without it the scene
    is observed here (default rig, ``noise``, ``level``, ``seed``). ``method`` is one of
    ``convonet`` (``model``, any :class:`OccupancyModel`, or the installed ConvONet of
    ``checkpoint``, default the shipped one), ``retrieval`` (database: the objects of
    ``train_scenes``, or ``per_category`` train-split objects per category), ``gt`` or ``hull``.
    ``upsampling_steps`` and ``threshold`` (MISE) default to the core's. With ``metrics_points``
    > 0 each object is scored against the ground truth. A replica in which the method built no
    object (each fell back to its convex hull or was left out) is an error unless
    ``allow_fallback``; each object's ``method`` in the report says what built it. Returns the
    :class:`ReconstructReport` as a dict (replica path, notes, seconds, per object).
    """
    if method not in METHODS:
        raise ValueError(f"method: unknown value {method!r} (expected one of {', '.join(METHODS)})")
    if method == "convonet" and model is None:
        model = occupancy_model(checkpoint)
    retrieval = RetrievalSource(
        train_scenes=None if train_scenes is None else os.fspath(train_scenes),
        **({} if per_category is None else {"per_category": int(per_category)}),
    )
    report = _r2s2r.reconstruct(
        os.fspath(scene),
        None if observation is None else os.fspath(observation),
        method,
        os.fspath(out_dir),
        model=model,
        retrieval=retrieval,
        upsampling_steps=None if upsampling_steps is None else int(upsampling_steps),
        threshold=None if threshold is None else float(threshold),
        cache_dir=None if cache_dir is None else os.fspath(cache_dir),
        metrics_points=int(metrics_points),
        observe=observe_params(noise=noise, level=level, seed=seed),
        allow_fallback=bool(allow_fallback),
    )
    return report.to_dict()


def training_samples(
    scenes: str | os.PathLike,
    *,
    noise: str = "kinect",
    level: float = 1.0,
    seed: int = 0,
    cloud_points: int | None = None,
    query_points: int | None = None,
) -> dict:
    """ConvONet samples of every object in the scenes of directory ``scenes`` (scene k observed
    on the default rig with seed + k): ``clouds`` (S, cloud_points, 3), ``points``
    (S, query_points, 3) float32 in each object's normalized frame (the first half uniform in
    the padded cube, the rest near the surface), ``occupancy`` (S, query_points) bool,
    ``categories``. The point counts default to the core's (3000 and 4096)."""
    return _r2s2r.training_samples(
        os.fspath(scenes),
        observe_params(noise=noise, level=level, seed=seed),
        None if cloud_points is None else int(cloud_points),
        None if query_points is None else int(query_points),
    )


def mesh_contains(mesh: str | os.PathLike, points) -> np.ndarray:
    """Which of ``points`` (N, 3), metres, lie inside the closed mesh file ``mesh``."""
    return _r2s2r.mesh_contains(os.fspath(mesh), np.ascontiguousarray(points, dtype=np.float64))


def show_replica(
    scene: str | os.PathLike,
    replica: str | os.PathLike,
    out: str | os.PathLike,
    *,
    width: int = REPLICA_PICTURE_SIZE[0],
    height: int = REPLICA_PICTURE_SIZE[1],
) -> None:
    """Draw ``scene`` above its ``replica`` (oblique and top views each) into the PNG ``out``."""
    _r2s2r.show_replica(os.fspath(scene), os.fspath(replica), os.fspath(out), int(width), int(height))
