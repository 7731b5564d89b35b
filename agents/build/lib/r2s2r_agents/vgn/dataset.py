"""VGN training samples from r2s2r label files: one object-centred 40³ grid each, densely annotated.

Every candidate of the file whose TCP lies inside a grid (any object's candidate, not only the
grid's own object) annotates the voxel containing its TCP (``floor((tcp - origin) / voxel)``;
voxel i spans ``[origin + i·v, origin + (i+1)·v)``, as the TSDF's voxel centres at ``(i + 0.5)·v``).
When several candidates fall in one voxel, the one with the highest ``mean_success`` wins (so a
positive beats a negative); ties go to the lower candidate index.

Maps per grid (R = 40): ``grid`` (1,R,R,R) f32 network input; ``mask`` (R,R,R) bool annotated;
``label`` (R,R,R) f32 1 = positive (0 where not annotated); ``quat`` (4,R,R,R) f32 the grasp
rotation as a unit quaternion **xyzw** (zeros where not annotated); ``width`` (R,R,R) f32 the
opening in **voxel units** (VGN's unit).

Augmentation (off by default) is VGN's yaw part: a random k·90° rotation about the grid's vertical
centre line, applied to the grid and to the candidates before annotation. VGN's z-shift is left
out: the grids are centred on their objects.
"""

from __future__ import annotations

import os

import numpy as np
import torch
from r2s2r import _r2s2r

REQUIRED = {
    "object_tsdfs": 4,
    "object_tsdf_origins": 2,
    "poses": 3,
    "widths": 1,
    "labels": 1,
    "mean_success": 1,
}


def rotation_to_quaternion(r: np.ndarray) -> np.ndarray:
    """Unit quaternions xyzw (..., 4) of rotation matrices (..., 3, 3), with w >= 0 (the core's conversion)."""
    r = np.asarray(r, dtype=np.float64)
    q = _r2s2r.rotations_to_quaternions(np.ascontiguousarray(r.reshape(-1, 3, 3)))
    return q.reshape(*r.shape[:-2], 4)


def quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions xyzw (..., 4), each normalised first (the core's conversion)."""
    q = np.asarray(q, dtype=np.float64)
    r = _r2s2r.quaternions_to_rotations(np.ascontiguousarray(q.reshape(-1, 4)))
    return r.reshape(*q.shape[:-1], 3, 3)


def annotate(
    poses: np.ndarray,
    widths: np.ndarray,
    labels: np.ndarray,
    mean_success: np.ndarray,
    origin: np.ndarray,
    voxel_size: float,
    resolution: int = 40,
) -> dict[str, np.ndarray]:
    """The annotation maps (``mask``, ``label``, ``quat``, ``width``) of one grid from world candidates."""
    r = resolution
    idx = np.floor((poses[:, :3, 3] - np.asarray(origin)[None]) / voxel_size).astype(np.int64)
    inside = np.all((idx >= 0) & (idx < r), axis=1)
    cand = np.flatnonzero(inside)
    flat = np.ravel_multi_index(tuple(idx[cand].T), (r, r, r))
    # Best first (highest mean success, then lowest index); np.unique keeps each voxel's first.
    order = np.lexsort((cand, -mean_success[cand]))
    _, first = np.unique(flat[order], return_index=True)
    keep = cand[order[first]]
    vox = flat[order[first]]
    out = {
        "mask": np.zeros(r**3, bool),
        "label": np.zeros(r**3, np.float32),
        "quat": np.zeros((4, r**3), np.float32),
        "width": np.zeros(r**3, np.float32),
    }
    out["mask"][vox] = True
    out["label"][vox] = labels[keep] > 0
    out["quat"][:, vox] = rotation_to_quaternion(poses[keep, :3, :3]).T
    out["width"][vox] = widths[keep] / voxel_size
    return {k: v.reshape(v.shape[:-1] + (r, r, r)) for k, v in out.items()}


def yaw_quarter_turns(poses: np.ndarray, grid: np.ndarray, origin: np.ndarray, voxel_size: float, k: int):
    """The grid and world candidate poses rotated by k·90° about the grid's vertical centre line."""
    r = grid.shape[0]
    c = np.asarray(origin, dtype=np.float64) + 0.5 * r * voxel_size
    a = 0.5 * np.pi * k
    rz = np.eye(4)
    rz[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    shift = np.eye(4)
    shift[:3, 3] = c
    back = np.eye(4)
    back[:3, 3] = -c
    # np.rot90 over axes (x, y) moves voxel (i, j) to (R-1-j, i) for k = 1, i.e. x → -y about the centre.
    return np.ascontiguousarray(np.rot90(grid, k, axes=(0, 1))), shift @ rz @ back @ poses


def read_label_file(path: str | os.PathLike) -> dict:
    """The fields of a label file that VGN needs, checked: ValueError names the file and field."""
    from r2s2r.label import load_labels

    p = os.fspath(path)
    d = load_labels(p)
    for key, ndim in REQUIRED.items():
        if key not in d:
            raise ValueError(f"{p}: field {key}: missing")
        if np.ndim(d[key]) != ndim:
            raise ValueError(f"{p}: field {key}: shape {np.shape(d[key])}, expected {ndim} dimensions")
    grids, origins = d["object_tsdfs"], d["object_tsdf_origins"]
    n, r = grids.shape[0], grids.shape[1]
    if grids.shape[1:] != (r, r, r) or origins.shape != (n, 3):
        raise ValueError(f"{p}: field object_tsdfs/object_tsdf_origins: shapes {grids.shape}, {origins.shape}")
    if not np.all(np.isfinite(grids)) or grids.min() < 0 or grids.max() > 1:
        raise ValueError(f"{p}: field object_tsdfs: values outside [0, 1] or not finite")
    m = d["poses"].shape[0]
    if d["poses"].shape != (m, 4, 4) or not np.all(np.isfinite(d["poses"])):
        raise ValueError(f"{p}: field poses: shape {d['poses'].shape}, expected finite (N, 4, 4)")
    for key in ("widths", "labels", "mean_success"):
        if d[key].shape != (m,):
            raise ValueError(f"{p}: field {key}: shape {d[key].shape}, expected ({m},) like poses")
    cfg = d.get("config", {})
    size, res = cfg.get("object_tsdf_size"), cfg.get("object_tsdf_resolution")
    if not isinstance(size, (int, float)) or not size > 0 or res != r:
        raise ValueError(
            f"{p}: field config: object_tsdf_size {size!r} / object_tsdf_resolution {res!r} (grids are {r}³)"
        )
    return {
        "path": p,
        "grids": grids.astype(np.float32),
        "origins": origins.astype(np.float64),
        "voxel_size": float(size) / r,
        "poses": d["poses"].astype(np.float64),
        "widths": d["widths"].astype(np.float64),
        "labels": d["labels"].astype(np.uint8),
        "mean_success": d["mean_success"].astype(np.float64),
        "object_ids": d["object_ids"].astype(np.int64) if "object_ids" in d else np.zeros(m, np.int64),
    }


class VGNDataset(torch.utils.data.Dataset):
    """All object grids of some label files, each with its annotation maps (see the module docstring)."""

    def __init__(self, paths, augment: bool = False, seed: int = 0):
        if isinstance(paths, (str, os.PathLike)):
            paths = [paths]
        if not paths:
            raise ValueError("labels: no label files given")
        self.files = [read_label_file(p) for p in paths]
        self.items = [(f, i) for f, d in enumerate(self.files) for i in range(len(d["grids"]))]
        if not self.items:
            raise ValueError(f"labels: {[os.fspath(p) for p in paths]} hold no object grids")
        self.augment = augment
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        f, g = self.items[i]
        d = self.files[f]
        grid, poses = d["grids"][g], d["poses"]
        if self.augment:
            grid, poses = yaw_quarter_turns(poses, grid, d["origins"][g], d["voxel_size"], int(self.rng.integers(4)))
        maps = annotate(
            poses, d["widths"], d["labels"], d["mean_success"], d["origins"][g], d["voxel_size"], grid.shape[0]
        )
        out = {k: torch.from_numpy(v) for k, v in maps.items()}
        out["grid"] = torch.from_numpy(np.ascontiguousarray(grid))[None]
        return out


def collate(samples: list[dict[str, torch.Tensor]]) -> dict[str, torch.Tensor]:
    """Stack a list of samples into a batch."""
    return {k: torch.stack([s[k] for s in samples]) for k in samples[0]}
