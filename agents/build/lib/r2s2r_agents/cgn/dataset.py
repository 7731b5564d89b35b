"""Per-point Contact-GraspNet targets from an r2s2r label file.

A cloud point is positive when a positive candidate's contact lies within ``radius`` (the
paper's 5 mm). Both contacts of a grasp count: the second finger's contact is the same grasp
seen from the other side (baseline -b, same approach and width). A positive point takes the
approach, baseline and width of its nearest positive contact; negatives get zeros. Targets
are computed once on the whole (cropped) cloud so that a training step only indexes them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
from r2s2r import _r2s2r
from r2s2r._r2s2r import TABLE_ID
from r2s2r.label import load_labels

CONTACT_RADIUS = 0.005

FIELDS = {
    "cloud_points": (None, 3),
    "cloud_ids": (None,),
    "poses": (None, 4, 4),
    "widths": (None,),
    "contacts": (None, 2, 3),
    "approach": (None, 3),
    "baseline": (None, 3),
    "labels": (None,),
}


@dataclass
class SceneTargets:
    """One label file's cloud with per-point targets and its positive grasps (TCP frame)."""

    path: str
    points: np.ndarray  # (M, 3) f4 world
    ids: np.ndarray  # (M,) u2 instance ids
    positive: np.ndarray  # (M,) bool
    approach: np.ndarray  # (M, 3) f4
    baseline: np.ndarray  # (M, 3) f4
    width: np.ndarray  # (M,) f4
    grasps: np.ndarray  # (P, 4, 4) f4 positive grasp poses
    chance: float  # mean success over all candidates


def check_fields(data: dict, path: str) -> None:
    """Raise ValueError naming ``path`` and the field when an array is missing or misshapen."""
    n = None
    for key, shape in FIELDS.items():
        if key not in data:
            raise ValueError(f"{path}: field {key}: missing (not an r2s2r label file?)")
        a = np.asarray(data[key])
        if a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
            raise ValueError(f"{path}: field {key}: shape {a.shape}, expected {shape}")
        if not np.issubdtype(a.dtype, np.number) or (a.dtype.kind == "f" and not np.isfinite(a).all()):
            raise ValueError(f"{path}: field {key}: not finite numbers")
        if key != "cloud_points" and key != "cloud_ids":
            if n is None:
                n = a.shape[0]
            elif a.shape[0] != n:
                raise ValueError(f"{path}: field {key}: {a.shape[0]} rows, but poses has {n}")
    if len(data["cloud_ids"]) != len(data["cloud_points"]):
        raise ValueError(
            f"{path}: field cloud_ids: {len(data['cloud_ids'])} rows, cloud_points has {len(data['cloud_points'])}"
        )
    if len(data["cloud_points"]) == 0:
        raise ValueError(f"{path}: field cloud_points: empty")


def crop_mask(points: np.ndarray, crop: float) -> np.ndarray:
    """Points within ``crop`` m of the world origin in x and y (all when ``crop`` <= 0)."""
    if crop <= 0:
        return np.ones(len(points), dtype=bool)
    return (np.abs(points[:, 0]) <= crop) & (np.abs(points[:, 1]) <= crop)


def load_targets(path: str | os.PathLike, crop: float = 0.35, radius: float = CONTACT_RADIUS) -> SceneTargets:
    """Read a label file and compute the per-point targets of its cropped cloud."""
    path = os.fspath(path)
    try:
        data = load_labels(path)
    except Exception as e:  # numpy's zip/pickle errors do not name the file
        if isinstance(e, ValueError) and path in str(e):
            raise
        raise ValueError(f"{path}: not a readable label file ({type(e).__name__}: {e})") from e
    check_fields(data, path)
    pts = np.asarray(data["cloud_points"], dtype=np.float32)
    ids = np.asarray(data["cloud_ids"], dtype=np.uint16)
    keep = crop_mask(pts, crop)
    pts, ids = pts[keep], ids[keep]
    pos = np.asarray(data["labels"]).astype(bool)
    contacts = np.asarray(data["contacts"], dtype=np.float64)[pos]
    a = np.asarray(data["approach"], dtype=np.float64)[pos]
    b = np.asarray(data["baseline"], dtype=np.float64)[pos]
    w = np.asarray(data["widths"], dtype=np.float64)[pos]
    # Both fingers: contact 0 with baseline b, contact 1 with -b.
    c_all = np.concatenate([contacts[:, 0], contacts[:, 1]])
    a_all = np.concatenate([a, a])
    b_all = np.concatenate([b, -b])
    w_all = np.concatenate([w, w])
    m = len(pts)
    positive = np.zeros(m, dtype=bool)
    ta = np.zeros((m, 3), dtype=np.float32)
    tb = np.zeros((m, 3), dtype=np.float32)
    tw = np.zeros(m, dtype=np.float32)
    if len(c_all):
        nearest, dist = _r2s2r.nearest_points(
            np.ascontiguousarray(c_all, dtype=np.float64), np.ascontiguousarray(pts, dtype=np.float64)
        )
        positive = dist <= radius
        ta[positive] = a_all[nearest[positive]]
        tb[positive] = b_all[nearest[positive]]
        tw[positive] = w_all[nearest[positive]]
    return SceneTargets(
        path=path,
        points=pts,
        ids=ids,
        positive=positive,
        approach=ta,
        baseline=tb,
        width=tw,
        grasps=np.asarray(data["poses"], dtype=np.float32)[pos],
        chance=float(np.mean(data["mean_success"])) if "mean_success" in data else float("nan"),
    )


def subsample(n_points: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` indices into ``n_points`` points, without replacement when there are enough."""
    if n_points == 0:
        raise ValueError("points: empty cloud")
    return rng.choice(n_points, size=n, replace=n_points < n)


def sample(scene: SceneTargets, n: int, rng: np.random.Generator) -> dict:
    """A seeded subsample of ``n`` points, centred on its mean, with the matching targets;
    ``grasps`` are shifted by the same centre."""
    idx = subsample(len(scene.points), n, rng)
    pts = scene.points[idx]
    centre = pts.mean(0)
    grasps = scene.grasps.copy()
    grasps[:, :3, 3] -= centre
    return {
        "points": pts - centre,
        "centre": centre,
        "positive": scene.positive[idx],
        "on_object": (scene.ids[idx] != 0) & (scene.ids[idx] != TABLE_ID),
        "approach": scene.approach[idx],
        "baseline": scene.baseline[idx],
        "width": scene.width[idx],
        "grasps": grasps,
    }
