"""Grasps from a trained Contact-GraspNet, in the r2s2r grasp frame (TCP origin, z approach, x closing)."""

from __future__ import annotations

import os

import numpy as np
import torch

from r2s2r_agents.cgn.dataset import TABLE_ID, crop_mask, subsample
from r2s2r_agents.cgn.model import CGNConfig, ContactGraspNet
from r2s2r_agents.cgn.train import FORMAT, VERSION
from r2s2r_agents.checkpoint import build_network, read_checkpoint


def load(path: str | os.PathLike) -> ContactGraspNet:
    """The network of a checkpoint written by :func:`agents.cgn.train.train`, in eval mode."""
    path = os.fspath(path)
    ckpt = read_checkpoint(path, "cgn", fmt=FORMAT, version=VERSION)
    return build_network(path, lambda c: ContactGraspNet(CGNConfig.from_dict(c)), ckpt)


def _nms(tcp: np.ndarray, order: np.ndarray, distance: float, limit: int) -> np.ndarray:
    """Greedy suppression in score order: drop grasps whose TCP lies within ``distance`` of a kept one."""
    keep: list[int] = []
    for i in order:
        if len(keep) >= limit:
            break
        if distance > 0 and keep and np.min(np.linalg.norm(tcp[keep] - tcp[i], axis=1)) < distance:
            continue
        keep.append(int(i))
    return np.asarray(keep, dtype=np.int64)


@torch.no_grad()
def predict(
    model: ContactGraspNet,
    points,
    segmentation=None,
    *,
    threshold: float = 0.0,
    max_grasps: int = 256,
    nms_distance: float = 0.01,
    seed: int = 0,
) -> dict:
    """Grasps on a world cloud ``points`` (N, 3): ``poses`` (G, 4, 4), ``widths``, ``scores``
    (sigmoid, >= ``threshold``), ``object_ids`` (the contact point's segmentation id, 0 without
    one), sorted by score, at most ``max_grasps``. With ``segmentation`` (N,) the table (65535)
    and background (0) get no grasps."""
    torch.set_num_threads(1)
    pts = np.asarray(points, dtype=np.float32)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.isfinite(pts).all():
        raise ValueError(f"points: shape {pts.shape}, expected finite (N, 3)")
    seg = None
    if segmentation is not None:
        seg = np.asarray(segmentation).astype(np.int64).ravel()
        if len(seg) != len(pts):
            raise ValueError(f"segmentation: {len(seg)} ids for {len(pts)} points")
    cfg = model.cfg
    keep = np.flatnonzero(crop_mask(pts, cfg.crop))
    empty = {
        "poses": np.zeros((0, 4, 4)),
        "widths": np.zeros(0),
        "scores": np.zeros(0),
        "object_ids": np.zeros(0, dtype=np.int64),
    }
    if len(keep) == 0:
        return empty
    rng = np.random.default_rng(seed)
    sel = keep[subsample(len(keep), cfg.input_points, rng)]
    x = pts[sel]
    centre = x.mean(0)
    model.eval()
    out = model(torch.from_numpy(x - centre).unsqueeze(0))
    idx = out["idx"][0].numpy()
    src = sel[idx]  # indices into the caller's cloud
    score = torch.sigmoid(out["score_logits"][0]).double().numpy()
    # The network's float32 Gram-Schmidt leaves frames ~1e-6 off orthonormal, which the simulator
    # rejects; redoing it in float64 gives exact rotations.
    a = out["approach"][0].double().numpy()
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = out["baseline"][0].double().numpy()
    b -= (b * a).sum(1, keepdims=True) * a
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    width = cfg.bin_centres().double().numpy()[out["width_logits"][0].argmax(-1).numpy()]
    width = np.clip(width, 0.0, cfg.max_width)
    ids = seg[src] if seg is not None else np.zeros(len(src), dtype=np.int64)
    ok = score >= threshold
    if seg is not None:
        ok &= (ids != 0) & (ids != TABLE_ID)
    c = pts[src].astype(np.float64)
    tcp = c + 0.5 * width[:, None] * b
    cand = np.flatnonzero(ok)
    order = cand[np.argsort(-score[cand], kind="stable")]
    chosen = _nms(tcp, order, nms_distance, max_grasps)
    if len(chosen) == 0:
        return empty
    poses = np.tile(np.eye(4), (len(chosen), 1, 1))
    bb, aa = b[chosen], a[chosen]
    poses[:, :3, 0] = bb
    poses[:, :3, 1] = np.cross(aa, bb)
    poses[:, :3, 2] = aa
    poses[:, :3, 3] = tcp[chosen]
    return {
        "poses": poses,
        "widths": width[chosen],
        "scores": score[chosen],
        "object_ids": ids[chosen].astype(np.int64),
    }


def predict_observation(model: ContactGraspNet, obs: dict, **kw) -> dict:
    """:func:`predict` on an env depth observation (``depth``, ``segmentation``, ``intrinsics``,
    ``extrinsics`` camera-to-world), fused into one world cloud."""
    from r2s2r.sensing import fused_cloud

    missing = [k for k in ("depth", "intrinsics", "extrinsics") if k not in obs]
    if missing:
        raise ValueError(f"obs: field {missing[0]}: missing (expected a depth observation)")
    views = {
        "depth": obs["depth"],
        "masks": obs.get("segmentation"),
        "intrinsics": obs["intrinsics"],
        "extrinsics": obs["extrinsics"],
    }
    points, ids = fused_cloud(views)
    return predict(model, points, ids if obs.get("segmentation") is not None else None, **kw)
