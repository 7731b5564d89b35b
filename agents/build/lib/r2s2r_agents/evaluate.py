"""Score a grasp policy in the original or rearranged scenes through ``R2S2RGrasp``.

This is the paper's Sim2Real step, with the ground-truth scene standing in for the real one.
Each (scene, seed) episode is observed once, with the labelling rig (6 ring cameras, 640 x 480,
SimKinect noise), and the policy turns that observation into scored grasps. For every object
it sees, its best ``grasps_per_object`` grasps on that object (by the contact's instance id) are
executed once each from the same initial state, with planner noise, in the native vector env.
An object without a predicted grasp is a failure (``no_grasp``): a network that finds nothing
has not grasped. Success is the env's reward: held after the lift, neighbours undisturbed.

A policy is any callable ``policy(obs) -> dict`` with ``poses`` (G,4,4) grasp frames (origin at
the TCP, z approach, x closing), ``widths`` (G,), ``scores`` (G,) and ``object_ids`` (G,)
instance ids (object index + 1); ``obs`` is the env's depth observation of one episode.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from r2s2r._r2s2r import TABLE_ID

Policy = Callable[[dict], dict]


@dataclass
class EvalArgs:
    """Where and how a policy is scored."""

    scenes: str
    scene_ids: list[str] | None = None
    variant: str = "original"
    gripper: str = "panda"
    seeds: list[int] = field(default_factory=lambda: [0])
    grasps_per_object: int = 1
    num_envs: int = 4
    cameras: int = 6
    image_size: tuple[int, int] = (640, 480)
    noise: str = "kinect"
    planner_noise: float = 1.0
    #: Drop predicted grasps whose gripper passes through the observed cloud before choosing,
    #: as the paper's MPlib planning does for CGN (not for VGN, following VGN's protocol).
    collision_filter: bool = False
    #: Observed points inside the gripper that make a collision (tolerates sensor noise).
    collision_points: int = 5
    #: VGN's evaluation protocol (``allow_contact=True``): only a gripper in collision at the
    #: pre-grasp pose fails, and contacts on the way in are left to the physics. False (default,
    #: the labeller's rule) also fails a grasp whose open gripper intersects the scene at the
    #: grasp pose; the tables of the README were measured so.
    allow_contact: bool = False
    progress: bool = True


def scene_objects(scenes: str) -> dict[str, list[dict]]:
    """Each scene id of a directory mapped to its objects (``category`` etc.), in index order."""
    from r2s2r import scenes as sc

    out = {}
    for name in sorted(os.listdir(scenes)):
        if name.endswith(".json"):
            d = sc.describe(os.path.join(scenes, name))
            out[d["id"]] = d["objects"]
    if not out:
        raise FileNotFoundError(f"{scenes}: holds no scene .json files")
    return out


def ranked(prediction: dict, oid: int) -> np.ndarray:
    """Indices of the prediction's grasps on object ``oid``, best score first (stable)."""
    ids = np.asarray(prediction["object_ids"]).astype(np.int64)
    scores = np.asarray(prediction["scores"], dtype=np.float64)
    mine = np.flatnonzero(ids == oid)
    return mine[np.argsort(-scores[mine], kind="stable")]


def choose(prediction: dict, visible: list[int], k: int) -> list[tuple[int, int, int | None]]:
    """(instance id, rank, index into the prediction or None) for the top ``k`` grasps of each
    visible object; an object without grasps gets one (id, 0, None)."""
    plan = []
    for oid in visible:
        mine = ranked(prediction, oid)[:k]
        if len(mine) == 0:
            plan.append((oid, 0, None))
        plan += [(oid, r, int(i)) for r, i in enumerate(mine)]
    return plan


def evaluate(policy: Policy, args: EvalArgs, predictions: dict | None = None) -> list[dict]:
    """One row per attempted (scene, seed, object, rank): the grasp, its score and its outcome.
    ``predictions``, if given, receives each episode's prediction as the grasps were chosen from
    it (after the collision filter), keyed by (scene id, seed): row ``rank`` of object ``oid``
    is ``ranked(prediction, oid)[rank]``."""
    from r2s2r.envs import R2S2RGraspVectorEnv

    objects = scene_objects(args.scenes)
    ids = args.scene_ids or sorted(objects)
    for sid in ids:
        if sid not in objects:
            raise ValueError(f"scene_ids: {sid!r} is not a scene of {args.scenes}")
    env = R2S2RGraspVectorEnv(
        num_envs=args.num_envs,
        autoreset_mode="disabled",
        scenes=args.scenes,
        split="all",
        variant=args.variant,
        gripper=args.gripper,
        obs_mode="depth",
        num_cameras=args.cameras,
        image_size=args.image_size,
        noise=args.noise,
        planner_noise=args.planner_noise,
        target="any",
        grasp_config={"allow_contact": args.allow_contact},
    )
    rows: list[dict] = []
    episodes = [(sid, s) for sid in ids for s in args.seeds]
    for e, (sid, seed) in enumerate(episodes):
        options = {"scene_id": sid, "variant": args.variant}
        # Every sub-env replays the same episode, so each grasp starts from the observed state.
        obs, _ = env.reset(seed=[seed] * args.num_envs, options=options)
        view = {k: v[0] for k, v in obs.items()}
        seg = view["segmentation"]
        visible = sorted(int(i) for i in np.unique(seg) if 0 < i < TABLE_ID)
        prediction = policy(view)
        if args.collision_filter:
            prediction = drop_colliding(prediction, view, args)
        if predictions is not None:
            predictions[(sid, seed)] = prediction
        plan = choose(prediction, visible, args.grasps_per_object)
        for oid, rank, i in plan:
            if i is None:
                rows.append(_row(sid, seed, args.variant, objects[sid], oid, rank, None, None, None))
        todo = [(oid, rank, i) for oid, rank, i in plan if i is not None]
        for b in range(0, len(todo), args.num_envs):
            batch = todo[b : b + args.num_envs]
            if b > 0:
                env.reset(seed=[seed] * args.num_envs, options=options)
            actions = [env.grasp_to_action(prediction["poses"][i], prediction["widths"][i]) for _, _, i in batch]
            actions += [actions[0]] * (args.num_envs - len(actions))
            _, reward, _, _, info = env.step(np.stack(actions))
            for j, (oid, rank, i) in enumerate(batch):
                outcome = {
                    "success": bool(reward[j] > 0.5),
                    "failure_reason": info["failure_reason"][j],
                    "grasped_object_id": int(info["grasped_object_id"][j]),
                }
                rows.append(_row(sid, seed, args.variant, objects[sid], oid, rank, prediction, i, outcome))
        if args.progress:
            print(f"\r  evaluate {args.variant} [{e + 1}/{len(episodes)}] {sid}", end="", file=sys.stderr, flush=True)
    if args.progress:
        print(file=sys.stderr)
    env.close()
    return rows


def drop_colliding(prediction: dict, view: dict, args: EvalArgs) -> dict:
    """The prediction without the grasps whose pre-shaped gripper passes through the observed
    cloud (table included) at the grasp or on its approach."""
    from r2s2r.sensing import fused_cloud, voxel_down_sample
    from r2s2r.sim import cloud_collisions

    if len(prediction["scores"]) == 0:
        return prediction
    obs = {"depth": view["depth"], "intrinsics": view["intrinsics"], "extrinsics": view["extrinsics"]}
    points, _ = fused_cloud(obs)
    # 4 mm voxels: finer than a finger, and a few hundred times fewer points than 6 views.
    points = voxel_down_sample(points, 0.004)["points"]
    hit = cloud_collisions(args.gripper, prediction["poses"], prediction["widths"], points, args.collision_points)
    return {k: np.asarray(v)[~hit] for k, v in prediction.items()}


def _row(sid, seed, variant, objects, oid, rank, prediction, i, outcome) -> dict:
    category = objects[oid - 1]["category"] if 0 < oid <= len(objects) else "unknown"
    row = {"scene": sid, "seed": seed, "variant": variant, "object_id": oid, "category": category, "rank": rank}
    if i is None:
        return {**row, "score": float("nan"), "success": False, "failure_reason": "no_grasp", "grasped_object_id": 0}
    return {**row, "score": float(prediction["scores"][i]), **outcome, "failure_reason": outcome["failure_reason"]}


def mean_std(values) -> tuple[float, float]:
    """Mean and population standard deviation, NaN for no values."""
    v = np.asarray(list(values), dtype=np.float64)
    return (float(v.mean()), float(v.std())) if len(v) else (float("nan"), float("nan"))


def success_by_scene(rows: list[dict], category: str | None = None) -> dict[tuple[str, int], float]:
    """Success rate of each (scene, seed) episode, over its objects' attempts (of one category)."""
    groups: dict[tuple[str, int], list[bool]] = {}
    for r in rows:
        if category is None or r["category"] == category:
            groups.setdefault((r["scene"], r["seed"]), []).append(r["success"])
    return {k: float(np.mean(v)) for k, v in groups.items()}


def summary(rows: list[dict]) -> dict:
    """Mean and std over episodes of the success rate, overall and per category, with the counts
    of each failure reason."""
    cats = sorted({r["category"] for r in rows})
    out = {"attempts": len(rows), "success": mean_std(success_by_scene(rows).values())}
    out["categories"] = {c: mean_std(success_by_scene(rows, c).values()) for c in cats}
    reasons: dict[str, int] = {}
    for r in rows:
        key = "success" if r["success"] else str(r["failure_reason"])
        reasons[key] = reasons.get(key, 0) + 1
    out["reasons"] = dict(sorted(reasons.items()))
    return out
