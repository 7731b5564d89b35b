"""Marshalling shared by the single and the vector env: keyword arguments to the Rust core,
spaces from its spec, actions to rows. No env logic lives here."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from gymnasium import spaces

from r2s2r import _r2s2r
from r2s2r.sim import SHIPPED, gripper_files

#: The shipped scene set (``scenes/default``: five test scenes).
DEFAULT_SCENES = SHIPPED.parent / "default"
#: Largest depth value in an observation, m (the renderer's ray length).
MAX_DEPTH = 100.0
#: Instance ids: 0 background, 65535 table, object index + 1.
TABLE_ID = 65535


def scene_dir(scenes: str | os.PathLike) -> str:
    """The folder of a scene set: ``"default"`` or a directory."""
    if os.fspath(scenes) == "default":
        return os.fspath(Path(os.environ.get("R2S2R_SCENES", DEFAULT_SCENES)))
    if not Path(scenes).is_dir():
        raise FileNotFoundError(f"scenes: {os.fspath(scenes)!r} is not a directory (or 'default')")
    return os.fspath(scenes)


def build(
    num_envs: int = 1,
    *,
    scenes: str | os.PathLike = "default",
    split: str = "test",
    variant: str = "original",
    replica: str | os.PathLike | None = None,
    gripper: str | os.PathLike = "panda",
    obs_mode: str = "depth",
    cameras: str = "ring",
    num_cameras: int = 3,
    camera_radius: float = 0.6,
    camera_height: float = 0.5,
    image_size: tuple[int, int] = (320, 240),
    noise: str = "none",
    noise_level: float = 1.0,
    planner_noise: float = 1.0,
    target: str = "any",
    points: int = 4096,
    tsdf_resolution: int = 40,
    workspace=None,
    grasp_config: dict | None = None,
    clutter: bool = False,
    max_attempts: int = 0,
    max_failures: int = 2,
) -> _r2s2r.GraspEnvs:
    """A batch of ``num_envs`` Rust envs; the arguments are documented on ``R2S2RGraspEnv``."""
    urdf, manifest, root = gripper_files(gripper)
    width, height = (int(v) for v in image_size)
    return _r2s2r.GraspEnvs(
        scene_dir(scenes),
        str(split),
        urdf,
        manifest,
        root,
        num_envs=int(num_envs),
        replica=None if replica is None else os.fspath(replica),
        variant=variant,
        target=target,
        obs_mode=obs_mode,
        rig=cameras,
        cameras=int(num_cameras),
        camera_radius=float(camera_radius),
        camera_height=float(camera_height),
        image_width=width,
        image_height=height,
        noise=noise,
        noise_level=float(noise_level),
        planner_noise=float(planner_noise),
        points=int(points),
        tsdf_resolution=int(tsdf_resolution),
        clutter=bool(clutter),
        max_attempts=int(max_attempts),
        max_failures=int(max_failures),
        workspace=None if workspace is None else [float(v) for v in np.ravel(workspace)],
        grasp_config=json.dumps(grasp_config or {}),
    )


def observation_space(spec: dict) -> spaces.Dict:
    """The single env's observation space, from the core's spec."""
    f32, u16 = np.float32, np.uint16
    target = spaces.Box(np.int32(0), np.int32(spec["max_objects"]), shape=(1,), dtype=np.int32)
    mode = spec["obs_mode"]
    if mode == "depth":
        k, h, w = spec["views"], spec["height"], spec["width"]
        d = {
            "depth": spaces.Box(f32(0.0), f32(MAX_DEPTH), shape=(k, h, w), dtype=f32),
            "segmentation": spaces.Box(0, TABLE_ID, shape=(k, h, w), dtype=u16),
            "intrinsics": spaces.Box(f32(-1e6), f32(1e6), shape=(k, 3, 3), dtype=f32),
            "extrinsics": spaces.Box(f32(-1e6), f32(1e6), shape=(k, 4, 4), dtype=f32),
        }
    elif mode == "pointcloud":
        n = spec["points"]
        low = np.tile(np.asarray(spec["workspace_min"], dtype=f32), (n, 1))
        high = np.tile(np.asarray(spec["workspace_max"], dtype=f32), (n, 1))
        d = {
            "points": spaces.Box(low, high, dtype=f32),
            "segmentation": spaces.Box(0, TABLE_ID, shape=(n,), dtype=u16),
        }
    else:
        r = spec["tsdf_resolution"]
        d = {
            "tsdf": spaces.Box(f32(0.0), f32(1.0), shape=(r, r, r), dtype=f32),
            "segmentation": spaces.Box(0, TABLE_ID, shape=(r, r, r), dtype=u16),
        }
    d["target"] = target
    return spaces.Dict(d)


def action_space() -> spaces.Box:
    """The normalized grasp action: x y z, qx qy qz qw, width, each in [-1, 1]."""
    return spaces.Box(np.float32(-1.0), np.float32(1.0), shape=(8,), dtype=np.float32)


def action_rows(action, num_envs: int) -> np.ndarray:
    """Actions as a (num_envs, 8) float64 array; a wrong shape raises ValueError."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape == (8,) and num_envs == 1:
        a = a[None]
    if a.shape != (num_envs, 8):
        raise ValueError(f"action: shape {a.shape}, expected {(num_envs, 8) if num_envs > 1 else (8,)}")
    return np.ascontiguousarray(a)


def grasp_action(core, pose, width: float) -> np.ndarray:
    """The action of a grasp: ``pose`` a 4x4 matrix (m; z = approach, x = closing), ``width`` m."""
    m = np.asarray(pose, dtype=np.float64)
    if m.shape != (4, 4):
        raise ValueError(f"pose: expected a 4x4 matrix, got shape {m.shape}")
    return np.asarray(core.grasp_to_action(m.ravel().tolist(), float(width)), dtype=np.float32)


def reset_options(options: dict | None) -> dict:
    """Reset options for the core: scene_index, scene_id, variant, target."""
    options = dict(options or {})
    known = {"scene_index", "scene_id", "variant", "target"}
    unknown = set(options) - known - {"reset_mask"}
    if unknown:
        raise ValueError(f"reset options: unknown keys {sorted(unknown)} (known: {sorted(known)})")
    return {k: options[k] for k in known if options.get(k) is not None}
