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


def bench_env(args) -> dict:
    """Median seconds per reset + step (one grasp attempt each), single env and native vector env."""
    import statistics
    import time

    import gymnasium as gym
    import numpy as np

    kwargs = {"variant": args.scene_variant, "obs_mode": args.obs_mode}
    out = {"attempts": args.attempts, "num_envs": args.num_envs, "seed": args.seed, **kwargs}
    env = gym.make("R2S2RGrasp", **kwargs)
    env.action_space.seed(args.seed)
    times = []
    for k in range(args.attempts + 2):
        t = time.perf_counter()
        env.reset(seed=args.seed + k)
        env.step(env.action_space.sample())
        if k >= 2:  # the first episodes fill the per-scene caches
            times.append(time.perf_counter() - t)
    single = statistics.median(times)
    out["single"] = {"median_s_per_attempt": single, "attempts_per_s": 1.0 / single}
    vec = gym.make_vec("R2S2RGrasp", num_envs=args.num_envs, **kwargs)
    vec.reset(seed=args.seed)
    vec.action_space.seed(args.seed)
    steps = max(1, args.attempts // args.num_envs)
    times = []
    for k in range(steps + 2):
        actions = np.asarray(vec.action_space.sample())
        t = time.perf_counter()
        vec.step(actions)  # every sub-env grasps, then resets in the same step (observation included)
        if k >= 2:
            times.append(time.perf_counter() - t)
    step = statistics.median(times)
    out["vector"] = {"median_s_per_step": step, "attempts_per_s": args.num_envs / step}
    out["speedup"] = out["vector"]["attempts_per_s"] / out["single"]["attempts_per_s"]
    return out
