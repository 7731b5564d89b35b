"""Grasps from a trained VGN: per-grid post-processing as VGN's ``detection.py``, then the union over grids.

Per grid: quality = sigmoid(logit), Gaussian-smoothed (σ = 1 voxel, radius 4, half-sample
symmetric border as scipy's default); voxels far from the observed surface are zeroed (below);
widths outside [min_width, max_width] are zeroed; quality below ``threshold`` is
zeroed; non-maximum suppression keeps voxels equal to the maximum of their 4³ neighbourhood
(scipy's ``maximum_filter(size=4)`` window, offsets -2..+1). Each survivor is a grasp with its TCP
at the voxel centre, the rotation of the predicted quaternion (xyzw) and the predicted width.

Surface mask. VGN keeps voxels within 2 dilation steps (6-connected) of observed free space
(grid > 0.5) that do not pass through observed inside voxels (0 < grid < 0.5): its grasp centres
lie on the free side of the surface. r2s2r's antipodal candidates put the TCP between the
fingertips, i.e. inside the object (measured on test_0000: 4 of 196 positive voxels survive VGN's
mask), so the default ``surface_mask="observed"`` keeps voxels within 2 dilation steps of any
observed voxel (grid > 0), inside or outside (195 of 196 survive). ``"vgn"`` is VGN's rule.

The evaluation of the paper uses one 40³ grid per object, centred on the object's axis-aligned
bounding box; :func:`predict_observation` builds those grids from a depth observation.
"""

from __future__ import annotations

import os

import numpy as np
import torch
import torch.nn.functional as F
from r2s2r import _r2s2r
from r2s2r._r2s2r import TABLE_ID

from r2s2r_agents.checkpoint import build_network, read_checkpoint
from r2s2r_agents.vgn.dataset import quaternion_to_rotation
from r2s2r_agents.vgn.model import VGN, VGNConfig


def load(path: str | os.PathLike) -> VGN:
    """A trained VGN (eval mode) from a checkpoint written by ``train``."""
    p = os.fspath(path)
    ckpt = read_checkpoint(p, "vgn", fmt="r2s2r-vgn", version=1)
    return build_network(p, lambda c: VGN(VGNConfig.from_dict(c)), ckpt)


def gaussian_smooth(vol: np.ndarray, sigma: float = 1.0) -> np.ndarray:
    """Separable Gaussian filter of a 3-D array (radius 4σ, 'symmetric' borders, as scipy's gaussian_filter)."""
    radius = int(4.0 * sigma + 0.5)
    x = np.arange(-radius, radius + 1)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    k /= k.sum()
    out = vol.astype(np.float64)
    for axis in range(3):
        pad = [(0, 0)] * 3
        pad[axis] = (radius, radius)
        p = np.pad(out, pad, mode="symmetric")
        n = out.shape[axis]
        out = sum(k[i] * np.take(p, np.arange(i, i + n), axis=axis) for i in range(len(k)))
    return out


def dilate(mask: np.ndarray, iterations: int, allowed: np.ndarray) -> np.ndarray:
    """Binary dilation with the 6-connected cross, restricted to ``allowed`` (scipy's ``mask``)."""
    out = mask & allowed
    for _ in range(iterations):
        grown = out.copy()
        for axis in range(3):
            for shift in (1, -1):
                moved = np.roll(out, shift, axis=axis)
                edge = [slice(None)] * 3
                edge[axis] = 0 if shift == 1 else -1
                moved[tuple(edge)] = False  # no wrap-around
                grown |= moved
        out = grown & allowed
    return out | (mask & allowed)


def max_filter4(vol: np.ndarray) -> np.ndarray:
    """The maximum over each voxel's 4³ window (offsets -2..+1, borders padded with the minimum)."""
    t = torch.from_numpy(np.ascontiguousarray(vol, dtype=np.float64))[None, None]
    t = F.pad(t, (2, 1, 2, 1, 2, 1), value=float(vol.min()))
    return F.max_pool3d(t, kernel_size=4, stride=1)[0, 0].numpy()


FINGER_DEPTH = 0.05  # VGN's finger depth: points up to this far behind the TCP lie between the fingers
FINGER_HALF_THICKNESS = 0.01  # half the Panda fingertip's extent across the closing axis, m


def centre_on_closing_axis(poses: np.ndarray, widths: np.ndarray, points: np.ndarray, voxel_size: float) -> np.ndarray:
    """Poses with each TCP moved along its closing axis (x) to the middle of the points between its
    fingers, by at most one voxel.

    VGN puts a grasp's TCP at a voxel centre, up to half a voxel (3.75 mm) per axis from where the
    annotated grasp had it; for the tight grasps of r2s2r's antipodal candidates (a few mm of
    clearance per finger) that offset along the closing axis puts a finger into the object
    (test_0000: the labels' own positives succeed 0.89 at their poses, 0.62 at voxel centres). The
    points between the open fingers say where the grasped part is; the rotation is unchanged.
    """
    out = poses.copy()
    if not len(out):
        return out
    # The core takes exact frames; a network's float32 rotation is orthonormal to about 1e-7.
    frames = np.array(poses, dtype=np.float64)
    frames[:, :3, :3] = _r2s2r.nearest_rotations(np.ascontiguousarray(frames[:, :3, :3]))
    half = 0.5 * np.asarray(widths, dtype=np.float64) + voxel_size
    ext = _r2s2r.closing_extents(
        frames, half.tolist(), np.ascontiguousarray(points, dtype=np.float64),
        FINGER_HALF_THICKNESS, FINGER_DEPTH, 0.5 * voxel_size,
    )  # fmt: skip
    shift = np.nan_to_num(np.clip(0.5 * (ext[:, 0] + ext[:, 1]), -voxel_size, voxel_size))
    out[:, :3, 3] += shift[:, None] * out[:, :3, 0]
    return out


def nearest_object(
    tcp: np.ndarray, points: np.ndarray, point_ids: np.ndarray, grid_ids: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """Instance id (G,) of the object nearest each TCP (G,3) among the objects whose grid (corners
    ``lo``, ``hi`` per id in ``grid_ids``) contains the TCP; 0 where none does."""
    best = np.full(len(tcp), np.inf)
    out = np.zeros(len(tcp), np.int64)
    for k, a, b in zip(grid_ids, lo, hi, strict=True):
        p = points[point_ids == k]
        inside = np.all((tcp >= a) & (tcp <= b), axis=1)
        if not len(p) or not inside.any():
            continue
        _, d = _r2s2r.nearest_points(
            np.ascontiguousarray(p, dtype=np.float64), np.ascontiguousarray(tcp, dtype=np.float64)
        )
        d[~inside] = np.inf
        closer = d < best
        best[closer], out[closer] = d[closer], k
    return out


def select(
    quality: np.ndarray,
    quat: np.ndarray,
    width: np.ndarray,
    grid: np.ndarray,
    *,
    threshold: float,
    min_width: float,
    max_width: float,
    surface_mask: str = "observed",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """VGN's post-processing of one grid (probabilities, quaternions, widths in voxels).

    Returns the surviving voxels (G, 3), their smoothed scores, quaternions (G, 4) and widths.
    """
    q = gaussian_smooth(quality)
    if surface_mask == "vgn":
        inside = (grid > 1e-3) & (grid < 0.5)
        valid = dilate(grid > 0.5, 2, ~inside)
    else:
        valid = dilate(grid > 1e-3, 2, np.ones(grid.shape, bool))
    q[~valid] = 0.0
    q[(width < min_width) | (width > max_width)] = 0.0
    q[q < threshold] = 0.0
    q[q < max_filter4(q)] = 0.0
    vox = np.argwhere(q > 0)
    return vox, q[tuple(vox.T)], quat[:, vox[:, 0], vox[:, 1], vox[:, 2]].T, width[tuple(vox.T)]


@torch.no_grad()
def predict(
    model: VGN,
    grids,
    origins,
    voxel_size: float,
    object_ids=None,
    *,
    threshold: float = 0.0,
    max_grasps: int = 256,
    min_width: float = 0.0,
    max_width: float = 0.08,
    surface_mask: str = "observed",
    batch: int = 8,
    points=None,
    point_ids=None,
) -> dict[str, np.ndarray]:
    """Grasps of grids (n,R,R,R) with minimum corners ``origins`` (n,3), best first.

    ``threshold`` is on the smoothed success probability; ``min_width``/``max_width`` in metres
    (default: VGN's 1 cm to the Panda's 8 cm opening; VGN used 7 cm); ``surface_mask`` "observed"
    or "vgn" (module docstring). Returns ``poses`` (G,4,4) f8 in the r2s2r grasp frame (TCP at the voxel
    centre), ``widths`` (G,) m, ``scores`` (G,), ``object_ids`` (G,) i8 (the grid's id, 0 if None).

    With the observed cloud ``points`` (N,3) and its instance ids ``point_ids`` (N,), each grasp's
    TCP is centred along its closing axis on the object points between the fingers
    (:func:`centre_on_closing_axis`) and the grasp is given to the nearest object whose grid holds
    its TCP (:func:`nearest_object`) instead of always the grid's own.
    """
    torch.set_num_threads(1)
    r = model.cfg.resolution
    grids = np.asarray(grids, dtype=np.float32)
    if grids.ndim == 3:
        grids = grids[None]
    n = len(grids)
    origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3) if n else np.zeros((0, 3))
    if grids.shape[1:] != (r, r, r):
        raise ValueError(f"grids: shape {grids.shape}, expected (n, {r}, {r}, {r})")
    if origins.shape != (n, 3):
        raise ValueError(f"origins: shape {origins.shape}, expected ({n}, 3)")
    if surface_mask not in ("observed", "vgn"):
        raise ValueError(f"surface_mask: {surface_mask!r} is not 'observed' or 'vgn'")
    if not (np.isfinite(voxel_size) and voxel_size > 0):
        raise ValueError(f"voxel_size: {voxel_size} must be > 0")
    ids = np.zeros(n, np.int64) if object_ids is None else np.asarray(object_ids, dtype=np.int64).reshape(-1)
    if ids.shape != (n,):
        raise ValueError(f"object_ids: shape {ids.shape}, expected ({n},)")
    model.eval()
    if points is not None:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        point_ids = np.asarray(point_ids, dtype=np.int64).reshape(-1)
        if point_ids.shape != (len(points),):
            raise ValueError(f"point_ids: shape {point_ids.shape}, expected ({len(points)},) like points")
        on_object = (point_ids != 0) & (point_ids != TABLE_ID)
        points, point_ids = points[on_object], point_ids[on_object]
    poses, widths, scores, out_ids, grid_of = [], [], [], [], []
    for s in range(0, n, batch):
        ql, qt, wd = model(torch.from_numpy(grids[s : s + batch])[:, None])
        prob = torch.sigmoid(ql).numpy()
        qt, wd = qt.contiguous().numpy(), wd.numpy()
        for j in range(len(prob)):
            g = s + j
            vox, sc, qq, ww = select(
                prob[j],
                qt[j],
                wd[j],
                grids[g],
                threshold=threshold,
                min_width=min_width / voxel_size,
                max_width=max_width / voxel_size,
                surface_mask=surface_mask,
            )
            m = np.tile(np.eye(4), (len(vox), 1, 1))
            m[:, :3, :3] = quaternion_to_rotation(qq) if len(vox) else np.zeros((0, 3, 3))
            m[:, :3, 3] = origins[g] + (vox + 0.5) * voxel_size
            poses.append(m)
            widths.append(ww.astype(np.float64) * voxel_size)
            scores.append(sc)
            out_ids.append(np.full(len(vox), ids[g], np.int64))
            grid_of.append(np.full(len(vox), g, np.int64))
    cat = lambda xs, shape: np.concatenate(xs) if xs else np.zeros(shape)  # noqa: E731
    poses, widths = cat(poses, (0, 4, 4)), cat(widths, (0,))
    scores, out_ids = cat(scores, (0,)), cat(out_ids, (0,)).astype(np.int64)
    if points is not None and len(points) and len(poses):
        poses = centre_on_closing_axis(poses, widths, points, voxel_size)
        # A voxel at the grid's edge may be centred up to half a voxel out: keep it in its grid.
        g_of = cat(grid_of, (0,)).astype(np.int64)
        poses[:, :3, 3] = np.clip(poses[:, :3, 3], origins[g_of], origins[g_of] + r * voxel_size)
        # Among the grids that hold the TCP (the grid's own always does), the nearest object owns it.
        near = nearest_object(poses[:, :3, 3], points, point_ids, ids, origins, origins + r * voxel_size)
        out_ids = np.where(near != 0, near, out_ids)
    order = np.argsort(-scores, kind="stable")[:max_grasps]
    return {"poses": poses[order], "widths": widths[order], "scores": scores[order], "object_ids": out_ids[order]}


def predict_observation(model: VGN, obs: dict, *, size: float = 0.30, **kw) -> dict[str, np.ndarray]:
    """Grasps from a depth observation: one 40³ grid per observed object, centred on its points'
        bounding box (the paper's evaluation), fused by ``r2s2r.sensing.tsdf``.

        ``obs`` holds ``depth`` (K,H,W) m, ``segmentation`` or ``masks`` (K,H,W) u16 instance ids
        (object index + 1; 0 background, 65535 table), ``intrinsics`` (K,3,3), ``extrinsics`` (K,4,4)
        camera to world. ``object_ids`` of the result are **instance ids** (object index + 1) of the object
    nearest each grasp's TCP in the fused cloud.
        ``kw`` goes to :func:`predict`.
    """
    from r2s2r import sensing

    for key in ("depth", "intrinsics", "extrinsics"):
        if key not in obs:
            raise ValueError(f"obs: field {key}: missing")
    seg = obs.get("segmentation", obs.get("masks"))
    if seg is None:
        raise ValueError("obs: field segmentation: missing (nor masks)")
    views = {"depth": obs["depth"], "masks": seg, "intrinsics": obs["intrinsics"], "extrinsics": obs["extrinsics"]}
    points, point_ids = sensing.fused_cloud(views)
    ids = np.unique(point_ids)
    ids = ids[(ids != 0) & (ids != TABLE_ID)]
    r = model.cfg.resolution
    grids, origins, voxel = [], [], size / r
    for i in ids:
        p = points[point_ids == i]
        centre = 0.5 * (p.min(0) + p.max(0))
        t = sensing.tsdf(views, centre=centre, size=size, resolution=r)
        grids.append(t["vgn_grid"])
        origins.append(t["origin"])
        voxel = float(t["voxel_size"])
    grids = np.asarray(grids, np.float32).reshape(-1, r, r, r)
    # The union over the grids is one scene-wide set of grasps: a grasp in one object's grid that
    # lies on a neighbour (the grids overlap) is the neighbour's grasp, so it is attributed by the
    # observed cloud, and its TCP centred between the fingers on that cloud.
    kw = {"points": points, "point_ids": point_ids, **kw}
    return predict(model, grids, np.asarray(origins).reshape(-1, 3), voxel, ids.astype(np.int64), **kw)
