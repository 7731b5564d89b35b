"""Posed depth cameras with Kinect-like noise, instance masks, scene pictures, point clouds and TSDFs."""

from __future__ import annotations

import os

import numpy as np

from r2s2r import _r2s2r
from r2s2r._r2s2r import (
    NORMALS_K,
    OUTLIER_NEIGHBORS,
    OUTLIER_STD_RATIO,
    PICTURE_FINGER_DEPTH,
    PICTURE_SIZE,
    TABLE_ID,
    CameraRig,
    NoiseModel,
    ObserveParams,
)


def observe_params(
    *,
    cameras: int | None = None,
    noise: str = "none",
    level: float = 1.0,
    seed: int = 0,
    rig: str = "ring",
    radius: float | None = None,
    height: float | None = None,
) -> ObserveParams:
    """The :class:`ObserveParams` of these settings: ``rig`` "ring" or "hemisphere" (``cameras``
    around the table centre at ``radius`` and ``height`` metres; left out, the core's default
    ring's) or "side" (VGN/GIGA's single side view); ``noise`` "none", "kinect" (SimKinect: pixel
    shift, 1/8-pixel disparity quantization, dot-pattern holes) or "gamma" (GIGA), scaled by
    ``level`` (0 = none)."""
    ring = CameraRig()
    rig_value = CameraRig.from_settings(
        rig,
        ring.count if cameras is None else int(cameras),
        ring.radius if radius is None else float(radius),
        ring.height if height is None else float(height),
    )
    return ObserveParams(rig=rig_value, noise=NoiseModel(noise), level=float(level), seed=int(seed))


def observe(scene: str | os.PathLike, out: str | os.PathLike, params: ObserveParams | None = None, **settings) -> dict:
    """Render depth and instance masks of ``scene`` and write them to ``out`` (.npz), atomically;
    the same seed gives the same bytes. ``params`` is an :class:`ObserveParams`, or ``settings``
    are those of :func:`observe_params`. Returns the :class:`ObserveReport` as a dict."""
    if params is None:
        params = observe_params(**settings)
    elif settings:
        raise ValueError(f"observe: give params or settings, not both (settings {sorted(settings)})")
    return _r2s2r.observe(os.fspath(scene), os.fspath(out), params).to_dict()


def load(path: str | os.PathLike) -> dict:
    """Read an observation: ``depth`` float32 (K, H, W) m, ``masks`` uint16 (K, H, W)
    (0 background, ``TABLE_ID`` 65535 table, i + 1 object i), ``intrinsics`` (K, 3, 3), ``extrinsics`` (K, 4, 4)
    camera-to-world in OpenCV axes."""
    return _r2s2r.load_observation(os.fspath(path))


def show(
    scene: str | os.PathLike, out: str | os.PathLike, *, width: int = PICTURE_SIZE[0], height: int = PICTURE_SIZE[1]
) -> None:
    """Draw ``scene`` from an oblique camera and from above, side by side, into the PNG ``out``."""
    _r2s2r.show_scene(os.fspath(scene), os.fspath(out), int(width), int(height))


def show_grasps(
    scene: str | os.PathLike,
    out: str | os.PathLike,
    poses,
    widths,
    scores=None,
    *,
    finger_depth: float = PICTURE_FINGER_DEPTH,
    width: int = PICTURE_SIZE[0],
    height: int = PICTURE_SIZE[1],
) -> None:
    """Draw ``scene`` as :func:`show` does with grasps over it: ``poses`` (G, 4, 4) grasp frames,
    ``widths`` (G,) m, ``scores`` (G,) in 0-1 (red 0 to green 1; default all 1), into the PNG ``out``."""
    p = np.ascontiguousarray(np.asarray(poses, dtype=np.float64).reshape(-1, 4, 4))
    w = np.asarray(widths, dtype=np.float64).ravel()
    s = np.ones(len(w)) if scores is None else np.asarray(scores, dtype=np.float64).ravel()
    _r2s2r.show_grasps(
        os.fspath(scene), os.fspath(out), p, w.tolist(), s.tolist(), float(finger_depth), int(width), int(height)
    )


def _views(observation, intrinsics=None, extrinsics=None):
    """(depth float32 (K,H,W), masks uint16 (K,H,W) or None, K (K,3,3), T (K,4,4)) from an
    observation dict, an ``.npz`` path, or depth arrays plus cameras."""
    if isinstance(observation, (str, os.PathLike)):
        observation = load(observation)
    if isinstance(observation, dict):
        depth, masks = observation["depth"], observation.get("masks")
        intrinsics, extrinsics = observation["intrinsics"], observation["extrinsics"]
    else:
        depth, masks = observation, None
        if intrinsics is None or extrinsics is None:
            raise ValueError("intrinsics, extrinsics: required with depth arrays")
    depth = np.ascontiguousarray(depth, dtype=np.float32)
    if depth.ndim == 2:
        depth = depth[None]
    k = np.asarray(intrinsics, dtype=np.float64)
    t = np.asarray(extrinsics, dtype=np.float64)
    k = np.ascontiguousarray(np.broadcast_to(k, (len(depth), 3, 3)) if k.ndim == 2 else k)
    t = np.ascontiguousarray(np.broadcast_to(t, (len(depth), 4, 4)) if t.ndim == 2 else t)
    if depth.ndim != 3:
        raise ValueError(f"depth: shape {depth.shape}, expected (K, H, W) or (H, W)")
    if masks is not None:
        masks = np.ascontiguousarray(masks, dtype=np.uint16)
    return depth, masks, k, t


def tsdf(
    observation,
    intrinsics=None,
    extrinsics=None,
    *,
    origin=None,
    centre=None,
    size: float = 0.30,
    resolution: int = 40,
    truncation_voxels: float = 4.0,
    depth_trunc: float = 2.0,
) -> dict:
    """Fuse posed depth into a TSDF (Open3D's ``UniformTSDFVolume`` semantics, as VGN and GIGA).

    ``observation`` is an observation dict (``load``), an ``.npz`` path, or depth float32 (K, H, W)
    with ``intrinsics`` (K, 3, 3) and ``extrinsics`` (K, 4, 4, camera to world). The default cube is
    VGN's: 40³ voxels over 30 cm with its minimum corner at (-0.15, -0.15, -0.05), truncation 4 voxels.
    Give ``origin`` (minimum corner) or ``centre`` to place it elsewhere.

    Returns ``tsdf`` (R, R, R) float32 in [-1, 1] (positive in free space), ``weight`` (views per
    voxel), ``vgn_grid`` (VGN's network input, surface at 0.5), all indexed [x][y][z]; ``origin``,
    ``voxel_size``, and the surface cloud ``surface_points`` / ``surface_normals`` (N, 3).
    """
    depth, _, k, t = _views(observation, intrinsics, extrinsics)
    if origin is not None and centre is not None:
        raise ValueError("origin, centre: give at most one")
    if centre is not None:
        origin = np.asarray(centre, dtype=np.float64) - 0.5 * float(size)
    origin = (-0.15, -0.15, -0.05) if origin is None else tuple(float(v) for v in origin)
    if len(origin) != 3:
        raise ValueError(f"origin: {origin} is not 3 numbers")
    return _r2s2r.tsdf_fuse(
        depth, k, t, origin, float(size), int(resolution), float(truncation_voxels), float(depth_trunc)
    )


def fused_cloud(observation, intrinsics=None, extrinsics=None) -> tuple[np.ndarray, np.ndarray]:
    """All views back-projected into one world cloud: points float64 (N, 3) and their mask ids
    uint16 (N,) (0 when the input has no masks). Depth 0 or NaN gives no point."""
    depth, masks, k, t = _views(observation, intrinsics, extrinsics)
    return _r2s2r.fused_cloud(depth, k, t, masks)


def object_clouds(
    observation,
    objects: int | None = None,
    *,
    voxel: float = 0.0,
    nb_neighbors: int = OUTLIER_NEIGHBORS,
    std_ratio: float = OUTLIER_STD_RATIO,
) -> list[np.ndarray]:
    """Per-object world clouds from an observation (dict or ``.npz`` path): entry i holds the
    points of mask id i + 1, optionally voxel down-sampled (``voxel`` m), then filtered by Open3D's
    statistical outlier rule (``nb_neighbors`` 0 = no filter). ``objects`` defaults to the largest
    object id in the masks. Objects no view saw get (0, 3) arrays."""
    depth, masks, k, t = _views(observation)
    if masks is None:
        raise ValueError("masks: the observation has none")
    if objects is None:
        ids = np.unique(masks)
        ids = ids[(ids != 0) & (ids != TABLE_ID)]
        objects = int(ids.max()) if len(ids) else 0
    return _r2s2r.object_clouds(depth, masks, k, t, int(objects), float(voxel), int(nb_neighbors), float(std_ratio))


def _points(points) -> np.ndarray:
    return np.ascontiguousarray(points, dtype=np.float64)


def voxel_down_sample(points, voxel: float, normals=None) -> dict:
    """Open3D's ``voxel_down_sample``: the mean point (and renormalised mean normal) of each
    occupied voxel of edge ``voxel`` m. Returns ``points`` and ``normals`` (M, 3)."""
    return _r2s2r.voxel_down_sample(_points(points), float(voxel), None if normals is None else _points(normals))


def estimate_normals(points, k: int = NORMALS_K, viewpoint=None) -> np.ndarray:
    """Unit normals (N, 3) by PCA of each point's ``k`` nearest neighbours (Open3D's default k is 30),
    flipped to face ``viewpoint`` (a camera centre) when given."""
    vp = None if viewpoint is None else tuple(float(v) for v in viewpoint)
    return _r2s2r.estimate_normals(_points(points), int(k), vp)


def remove_statistical_outliers(
    points, nb_neighbors: int = OUTLIER_NEIGHBORS, std_ratio: float = OUTLIER_STD_RATIO
) -> np.ndarray:
    """Indices (int64, ascending) kept by Open3D's ``remove_statistical_outlier``."""
    return _r2s2r.statistical_outliers(_points(points), int(nb_neighbors), float(std_ratio))


def remove_radius_outliers(points, nb_points: int, radius: float) -> np.ndarray:
    """Indices (int64, ascending) kept by Open3D's ``remove_radius_outlier``: more than
    ``nb_points`` points (self included) strictly within ``radius`` m."""
    return _r2s2r.radius_outliers(_points(points), int(nb_points), float(radius))


def bench(
    input: str | os.PathLike,
    *,
    reps: int = 20,
    warmup: int = 3,
    threads: int = 1,
    tasks=(),
    save_depth=None,
    save_seg=None,
) -> list[str]:
    """Run the shared sensing peer harness's tasks (shared/bench/sensing) on ``input``; one JSON line per task."""
    fs = lambda p: None if p is None else os.fspath(p)  # noqa: E731
    return _r2s2r.bench_sensing(
        os.fspath(input), int(reps), int(warmup), int(threads), list(tasks), fs(save_depth), fs(save_seg)
    )
