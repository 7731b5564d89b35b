"""Marshalling shared by the single and the vector env: keyword arguments to the Rust core (and
its defaults to the envs' signatures), spaces from its spec, actions to rows, and pickling. No
env logic lives here."""

from __future__ import annotations

import inspect
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from r2s2r import _r2s2r, shipped

# The renderer's ray length (m) and the table's instance id bound the observation spaces.
from r2s2r._r2s2r import MAX_DEPTH, TABLE_ID, GraspConfig
from r2s2r.sim import load_gripper


def scene_dir(scenes: str | os.PathLike) -> str:
    """The folder of a scene set: ``"default"`` or a directory."""
    if os.fspath(scenes) == "default":
        return os.fspath(shipped.scenes())
    if not Path(scenes).is_dir():
        raise FileNotFoundError(f"scenes: {os.fspath(scenes)!r} is not a directory (or 'default')")
    return os.fspath(scenes)


#: The core's defaults of the envs' keyword arguments (``_r2s2r.env_defaults()``): the envs'
#: signatures read their defaults from here, so that each value is defined once, in Rust.
DEFAULTS: dict = _r2s2r.env_defaults()


def build(
    num_envs: int,
    *,
    server: str | None,
    server_token: str | None,
    server_ca: str | os.PathLike | None,
    render_mode: str | None,
    render_size: tuple[int, int],
    scenes: str | os.PathLike,
    split: str,
    variant: str,
    replica: str | os.PathLike | None,
    gripper: str | os.PathLike,
    obs_mode: str,
    cameras: str,
    num_cameras: int,
    camera_radius: float,
    camera_height: float,
    image_size: tuple[int, int],
    noise: str,
    noise_level: float,
    planner_noise: float,
    target: str,
    points: int,
    tsdf_resolution: int,
    workspace,
    grasp_config: GraspConfig | Mapping[str, Any] | None,
    clutter: bool,
    max_attempts: int,
    max_failures: int,
) -> _r2s2r.GraspEnvs:
    """A batch of ``num_envs`` Rust envs, in this process or (``server``) in an ``r2s2r serve``
    process; the arguments are documented on ``R2S2RGraspEnv``, which supplies every one (its
    defaults are the core's)."""
    if server is not None:
        from r2s2r.remote import RemoteCore

        remote_only = {"server", "server_token", "server_ca", "render_mode"}
        settings = {k: v for k, v in locals().items() if k in CORE_ARGUMENTS and k not in remote_only}
        token = server_token if server_token is not None else os.environ.get("R2S2R_SERVER_TOKEN")
        return RemoteCore(server, num_envs, settings, token=token, ca=server_ca, render_mode=render_mode)
    width, height = (int(v) for v in image_size)
    config = grasp_config if isinstance(grasp_config, GraspConfig) else GraspConfig(**dict(grasp_config or {}))
    return _r2s2r.GraspEnvs(
        scene_dir(scenes),
        str(split),
        load_gripper(gripper),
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
        grasp_config=config,
    )


#: The names of the core's keyword arguments (``build``'s), which an env keeps to rebuild itself.
CORE_ARGUMENTS: tuple[str, ...] = tuple(inspect.signature(build).parameters)[1:]


def core_arguments(values: Mapping[str, Any]) -> dict:
    """The core's keyword arguments among ``values`` (an ``__init__``'s ``locals()``)."""
    return {k: values[k] for k in CORE_ARGUMENTS}


def close(core) -> None:
    """Closes a remote core's worlds and channel; a local core needs nothing."""
    if hasattr(core, "close"):
        core.close()


def keyword_only(func) -> inspect.Signature:
    """The keyword-only parameters of ``func``, as a signature of their own (to ``bind`` with)."""
    return inspect.Signature([p for p in inspect.signature(func).parameters.values() if p.kind is p.KEYWORD_ONLY])


def extend_signature(func, keywords: inspect.Signature) -> None:
    """Shows ``keywords`` in place of ``func``'s ``**kwargs`` (to ``inspect.signature``, ``help``),
    so that the vector env lists the single env's arguments and their defaults without a copy."""
    own = [p for p in inspect.signature(func).parameters.values() if p.kind is not p.VAR_KEYWORD]
    names = {p.name for p in own}
    func.__signature__ = inspect.Signature(own + [p for p in keywords.parameters.values() if p.name not in names])


def check_render_mode(render_mode: str | None, modes: list[str]) -> None:
    """Raises ValueError unless ``render_mode`` is one of ``modes`` or None."""
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode: {render_mode!r}, expected one of {modes} or None")


class PickleByReplay:
    """Pickling and ``copy.deepcopy`` for an env over a native core, which cannot be pickled
    itself: the core is rebuilt from the env's keyword arguments (``self._kwargs``) and every
    sub-env's episode is replayed (reset with its seed and options, its steps taken again),
    so the copy continues byte for byte. The rest (random generators, spaces, last
    observations) pickles as it is. A replay takes as long as the steps it repeats."""

    _core: _r2s2r.GraspEnvs
    _kwargs: dict

    def __getstate__(self) -> dict:
        state = {k: v for k, v in self.__dict__.items() if k != "_core"}
        state["_episodes"] = self._core.episodes()
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        episodes = state.pop("_episodes")
        core = build(len(episodes), **state["_kwargs"])
        core.replay(episodes)
        self.__dict__.update(state, _core=core)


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


#: The options a reset takes (besides a vector env's ``reset_mask``), local or remote.
RESET_OPTIONS: tuple[str, ...] = ("scene_index", "scene_id", "variant", "target")


def reset_options(options: dict | None) -> dict:
    """Reset options for the core: scene_index, scene_id, variant, target."""
    options = dict(options or {})
    known = set(RESET_OPTIONS)
    unknown = set(options) - known - {"reset_mask"}
    if unknown:
        raise ValueError(f"reset options: unknown keys {sorted(unknown)} (known: {sorted(known)})")
    return {k: options[k] for k in known if options.get(k) is not None}
