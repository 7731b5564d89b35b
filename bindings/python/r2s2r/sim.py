"""Grasp trials in rapier: plan, approach, close with force-limited motors, lift, judge.

A gripper is a folder with one ``*.urdf`` and a ``manifest.json``, or a URDF file with the
manifest beside it (the shipped ones are in ``r2s2r.shipped.grippers()``; ``r2s2r.grippers``
imports new ones), loaded as a :class:`Gripper`.

Failure reasons (``outcome["failure_reason"]``):

| reason | meaning |
|---|---|
| ``collision_on_approach`` | gripper intersects the scene at the grasp/pre-grasp pose, or hit the table |
| ``planning_failure`` | no collision-free path from the start pose to the pre-grasp pose |
| ``empty`` | the fingers closed without touching the target from both sides |
| ``slip`` | the target was not held above the hold height after the lift |
| ``neighbour_disturbed`` | held, but a neighbour tilted > 15° or moved > 2 cm |
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from r2s2r import _r2s2r, shipped
from r2s2r._r2s2r import CLOUD_COLLISION_POINTS, GraspConfig, Gripper


def gripper_folder(gripper: str | os.PathLike) -> Path:
    """The folder or URDF file of a gripper: a path that exists, else a shipped gripper's name (or
    one under ``$R2S2R_GRIPPERS``)."""
    path = Path(gripper)
    return path if path.exists() else shipped.grippers() / str(gripper)


def gripper_files(gripper: str | os.PathLike) -> tuple[str, str, str]:
    """(urdf, manifest, package_root) of a shipped gripper name, a gripper folder (exactly one
    ``*.urdf``) or a URDF file with ``manifest.json`` beside it."""
    urdf, manifest = _r2s2r.gripper_files(os.fspath(gripper_folder(gripper)))
    return os.fspath(urdf), os.fspath(manifest), os.fspath(Path(urdf).parent)


def load_gripper(gripper: str | os.PathLike | Gripper) -> Gripper:
    """A :class:`Gripper` from a shipped name, a gripper folder or a URDF file (see :func:`gripper_files`)."""
    if isinstance(gripper, Gripper):
        return gripper
    return Gripper(*gripper_files(gripper))


def simulate_grasp(
    scene_path: str | os.PathLike,
    gripper: str | os.PathLike | Gripper,
    pose,
    width: float,
    target: int,
    seed: int = 0,
    config: GraspConfig | None = None,
    **fields,
) -> dict:
    """Run one grasp trial on a saved scene.

    ``pose`` is the grasp frame as a 4x4 matrix (float, metres; z = approach, x = closing);
    ``width`` the opening in metres; ``config`` a :class:`GraspConfig`, or ``fields`` some of
    its fields (``lift_height``, ``shake_cycles``, ``planner={"noise_scale": 0}``, ...).
    Returns the outcome dict with ``is_success`` and ``failure_reason``.
    """
    m = np.asarray(pose, dtype=np.float64)
    if m.shape != (4, 4):
        raise ValueError(f"pose: expected a 4x4 matrix, got shape {m.shape}")
    config = (config or GraspConfig()).replace(**fields)
    return load_gripper(gripper).simulate_grasp(
        os.fspath(scene_path), m.ravel().tolist(), float(width), int(target), int(seed), config
    )


def cloud_collisions(
    gripper: str | os.PathLike | Gripper, poses, widths, points, min_points: int = CLOUD_COLLISION_POINTS, **fields
) -> np.ndarray:
    """For each grasp (``poses`` (G,4,4), ``widths`` (G,)), whether the pre-shaped gripper passes
    through at least ``min_points`` of the observed cloud ``points`` (N,3) at the grasp pose or on
    its approach: what a planner that sees only the depth can avoid. ``fields``: ``GraspConfig``
    fields (``width_margin``, ``pregrasp_distance``). Each pose's 3x3 block is replaced by its
    nearest rotation, so float32 frames from a network are accepted. Returns bool (G,)."""
    m = np.array(poses, dtype=np.float64).reshape(-1, 4, 4)
    m[:, :3, :3] = _r2s2r.nearest_rotations(np.ascontiguousarray(m[:, :3, :3]))
    w = np.asarray(widths, dtype=np.float64).ravel()
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
    hit = load_gripper(gripper).cloud_collisions(
        m.reshape(-1, 16).tolist(), w.tolist(), pts, int(min_points), GraspConfig(**fields)
    )
    return np.asarray(hit, dtype=bool)


def bench_can_grasp(variant: str = "both", trials: int = 20, warmup: int = 3, label: str = "default") -> list[str]:
    """The peers' standard can-grasp trial (shared/bench/peers): one JSON line per run."""
    return list(_r2s2r.bench_can_grasp(variant, int(trials), int(warmup), label))
