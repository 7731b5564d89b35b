"""``r2s2r bench``: release-build timings of each stage, as medians."""

from __future__ import annotations

import json


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time a stage (release build, medians)",
        description="Times a stage of the pipeline in the release build and prints medians as JSON.",
    )
    p.add_argument(
        "what",
        choices=["objects", "can-grasp", "env"],
        help="objects: build the 546-object set; sample+settle a scene. "
        "can-grasp: the peers' standard can-grasp trial (one JSON line, as shared/bench/peers). "
        "env: grasp attempts per second through R2S2RGrasp (reset + step, observation included), "
        "single env vs the native vector env",
    )
    p.add_argument("--repeats", type=int, default=5, help="objects: timed repetitions (default 5)")
    p.add_argument("--seed", type=int, default=0, help="objects: seed (default 0)")
    p.add_argument("--trials", type=int, default=20, help="can-grasp: timed trials per variant (default 20)")
    p.add_argument("--warmup", type=int, default=3, help="can-grasp: untimed trials first (default 3)")
    p.add_argument("--label", default="default", help="can-grasp: configuration name in the JSON line")
    p.add_argument("--variant", choices=["single", "clutter", "both"], default="both", help="can-grasp variant")
    p.add_argument("--attempts", type=int, default=20, help="env: timed grasp attempts per setting (default 20)")
    p.add_argument("--num-envs", type=int, default=2, help="env: sub-envs of the native vector env (default 2)")
    p.add_argument(
        "--scene-variant",
        choices=["original", "rearranged"],
        default="original",
        help="env: original scenes (worlds and clean views cached per scene) or rearranged ones "
        "(a new scene, world and render every episode)",
    )
    p.add_argument("--obs-mode", choices=["depth", "pointcloud", "tsdf"], default="depth", help="env: observation")
    p.add_argument(
        "--policy",
        choices=["random", "top-down"],
        default="top-down",
        help="env: random actions (most fail early), or a top-down grasp over a random target's "
        "points (full trials; uses the point-cloud observation)",
    )
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import _r2s2r

    if args.what == "env":
        print(json.dumps(bench_env(args), indent=2))
        return 0
    if args.what == "can-grasp":
        from r2s2r.sim import bench_can_grasp

        for line in bench_can_grasp(args.variant, args.trials, args.warmup, args.label):
            print(line, flush=True)
        return 0
    print(json.dumps(json.loads(_r2s2r.bench_objects(args.repeats, args.seed)), indent=2))
    return 0


def top_down_actions(obs: dict, env):
    """Per sub-env, a top-down grasp 3 cm below the top of the target's points, at their centre."""
    import numpy as np

    rows = []
    for points, seg, target in zip(obs["points"], obs["segmentation"], obs["target"][:, 0], strict=True):
        mine = points[seg == target]
        if len(mine) == 0:
            rows.append(np.zeros(8))
            continue
        (lo, hi), top = np.percentile(mine[:, :2], [5, 95], axis=0), mine[:, 2].max()
        pose = np.diag([1.0, -1.0, -1.0, 1.0])
        pose[:3, 3] = [*(0.5 * (lo + hi)), max(top - 0.03, 0.01)]
        rows.append(env.grasp_to_action(pose, 0.08))
    return np.asarray(rows, dtype=np.float32)


def bench_env(args) -> dict:
    """Median seconds per reset + step (one grasp attempt each), single env and native vector env."""
    import statistics
    import time

    import gymnasium as gym
    import numpy as np

    kwargs = {"variant": args.scene_variant, "obs_mode": args.obs_mode}
    if args.policy == "top-down":
        kwargs.update(obs_mode="pointcloud", target="random")
    out = {"attempts": args.attempts, "num_envs": args.num_envs, "seed": args.seed, "policy": args.policy, **kwargs}
    env = gym.make("R2S2RGrasp", **kwargs)
    env.action_space.seed(args.seed)

    def act(obs, batched: bool):
        if args.policy == "random":
            return None
        if batched:
            return top_down_actions(obs, single_env)
        return top_down_actions({k: v[None] for k, v in obs.items()}, single_env)[0]

    single_env = env.unwrapped
    times, successes = [], 0
    for k in range(args.attempts + 2):
        t = time.perf_counter()
        obs, _ = env.reset(seed=args.seed + k)
        a = act(obs, False)
        _, _, _, _, info = env.step(env.action_space.sample() if a is None else a)
        if k >= 2:  # the first episodes fill the per-scene caches
            times.append(time.perf_counter() - t)
            successes += info["is_success"]
    single = statistics.median(times)
    out["single"] = {"median_s_per_attempt": single, "attempts_per_s": 1.0 / single, "successes": successes}
    vec = gym.make_vec("R2S2RGrasp", num_envs=args.num_envs, **kwargs)
    obs, _ = vec.reset(seed=args.seed)
    vec.action_space.seed(args.seed)
    steps = max(1, args.attempts // args.num_envs)
    times, successes = [], 0
    for k in range(steps + 2):
        t = time.perf_counter()
        a = act(obs, True)
        # Every sub-env grasps, then resets in the same step: its next observation is included.
        obs, reward, _, _, _ = vec.step(np.asarray(vec.action_space.sample()) if a is None else a)
        if k >= 2:
            times.append(time.perf_counter() - t)
            successes += int(reward.sum())
    step = statistics.median(times)
    out["vector"] = {"median_s_per_step": step, "attempts_per_s": args.num_envs / step, "successes": successes}
    out["speedup"] = out["vector"]["attempts_per_s"] / out["single"]["attempts_per_s"]
    return out
