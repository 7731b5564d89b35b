"""The benchmarks of ``r2s2r bench``: release-build timings of labelling, Ray, reconstruction and
the env, as medians. Each takes the parsed ``r2s2r bench`` arguments and returns a JSON-ready dict.
"""

from __future__ import annotations

import json
import os
import time


def ten_object_scene(seed: int) -> str:
    """A generated 10-object test scene in a temporary folder."""
    import tempfile

    from r2s2r import scenes

    out = tempfile.mkdtemp(prefix="r2s2r-bench-scene-")
    scenes.generate("test", 1, seed, out, min_objects=10, max_objects=10)
    return os.path.join(out, sorted(f for f in os.listdir(out) if f.endswith(".json"))[0])


def pybullet_trial_ms(path: str) -> float | None:
    """Median CPU ms per clutter trial of VGN's PyBullet configuration in a peers' results file."""
    with open(path) as lines:
        for line in lines:
            if not line.startswith("{"):
                continue
            r = json.loads(line)
            if r.get("sim") == "pybullet" and "vgn" in r.get("config", "") and "variants" in r:
                return r["variants"]["clutter"]["cpu_ms"]["median"]
    return None


def bench_label(args) -> dict:
    """Labels one scene once with every core and reports the cost per labelled grasp."""
    import tempfile

    from r2s2r.label import label

    scene = args.scene or ten_object_scene(args.seed)
    out = os.path.join(tempfile.mkdtemp(prefix="r2s2r-bench-label-"), "labels.npz")
    cpu0 = time.process_time()
    r = label(scene, out, seed=args.seed, progress=False, candidates=args.candidates, trials=args.label_trials)
    r["cpu_seconds"] = time.process_time() - cpu0
    trials = r["candidates"] * r["trials"]
    r["ms_per_trial_wall"] = 1e3 * r["seconds"] / max(trials, 1)
    r["load_average"] = os.getloadavg()
    if args.peer_results:
        ms = pybullet_trial_ms(args.peer_results)
        if ms is not None:
            # The same trials in VGN's labeller, one PyBullet process per core.
            est = ms * trials / 1e3 / r["threads"]
            r["pybullet_vgn_estimate_seconds"] = est
            r["speedup_vs_pybullet_vgn"] = est / r["seconds"]
    return r


def bench_reconstruct(args) -> dict:
    """Median over ``--repeats`` replicas of one scene (after one untimed run that loads the model)."""
    import statistics
    import tempfile

    from r2s2r import reconstruct, shipped

    scene = args.scene or os.path.join(shipped.scenes(), "test_0000.json")
    model = reconstruct.occupancy_model(None) if args.method == "convonet" else None
    runs = []
    repeats = max(1, args.repeats)
    for k in range(repeats + 1):
        with tempfile.TemporaryDirectory() as out, tempfile.TemporaryDirectory() as cache:
            r = reconstruct.reconstruct(scene, out, method=args.method, model=model, cache_dir=cache, metrics_points=0)
        n = len(r["objects"])
        if k > 0:
            runs.append({"wall": r["seconds"] / n, **{s: v / n for s, v in r["stage_seconds"].items()}})
    return {
        "scene": scene,
        "method": args.method,
        "objects": n,
        "repeats": repeats,
        "seconds_per_object": {key: statistics.median(r[key] for r in runs) for key in runs[0]},
        "wall_per_object_runs": [round(r["wall"], 3) for r in runs],
        "load_average": os.getloadavg(),
    }


def bench_ray(args) -> dict:
    """Labelling throughput (labelled candidates per second) locally and on Ray with 1 and 2
    workers, the same run each time (same seed, same bytes), median of ``--repeats``."""
    import statistics
    import tempfile

    import ray

    from r2s2r.label import label

    scene = args.scene or ten_object_scene(args.seed)
    settings = {"candidates": args.candidates, "trials": args.label_trials}
    result: dict = {"scene": scene, **settings, "load_average_start": os.getloadavg()}
    for name, workers in [("local", None), ("ray_1_worker", 1), ("ray_2_workers", 2)]:
        if workers is not None:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        times = []
        for _ in range(max(1, args.repeats)):
            out = os.path.join(tempfile.mkdtemp(prefix="r2s2r-bench-ray-"), "labels.npz")
            t = time.perf_counter()
            r = label(scene, out, seed=args.seed, progress=False, ray=None if workers is None else "local", **settings)
            times.append(time.perf_counter() - t)
        if workers is not None:
            ray.shutdown()
        med = statistics.median(times)
        result[name] = {"seconds_median": med, "candidates_per_second": r["candidates"] / med, "runs": times}
    base = result["local"]["seconds_median"]
    for name in ("ray_1_worker", "ray_2_workers"):
        result[name]["speed_vs_local"] = base / result[name]["seconds_median"]
    result["load_average_end"] = os.getloadavg()
    return result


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
    """Grasp attempts per second (reset + policy + step, observation included), single env and
    native vector env, over the same episodes; the median of ``--repeats`` timed passes.

    Process CPU time (all threads) per attempt is reported beside the wall time: on a loaded
    machine the wall time mostly measures waiting for a core, the CPU time still the work.
    """
    import statistics
    import time

    import gymnasium as gym
    import numpy as np

    kwargs = {"variant": args.scene_variant, "obs_mode": args.obs_mode}
    if args.policy == "top-down":
        kwargs.update(obs_mode="pointcloud", target="random")
    n = args.num_envs
    out = {"attempts": args.attempts, "repeats": args.repeats, "num_envs": n, "policy": args.policy, **kwargs}
    env = gym.make("R2S2RGrasp", **kwargs)
    # Sub-env i reset with seed s runs what R2S2RGraspEnv.reset(seed=s) runs, so the vector env
    # times the very same episodes; its resets are explicit (autoreset disabled) and timed.
    vec = gym.make_vec("R2S2RGrasp", num_envs=n, autoreset_mode="disabled", **kwargs)
    seeds = [args.seed + k for k in range(args.attempts - args.attempts % n)]

    def act(obs: dict, seeds: list[int]) -> np.ndarray:
        """(len(seeds), 8) actions; a random action depends only on its episode's seed."""
        if args.policy == "random":
            return np.stack([np.random.default_rng(s).uniform(-1, 1, 8) for s in seeds]).astype(np.float32)
        return top_down_actions(obs, env.unwrapped)

    def single_pass() -> int:
        wins = 0
        for s in seeds:
            obs, _ = env.reset(seed=s)
            wins += env.step(act({k: v[None] for k, v in obs.items()}, [s])[0])[4]["is_success"]
        return wins

    def vector_pass() -> int:
        wins = 0
        for i in range(0, len(seeds), n):
            obs, _ = vec.reset(seed=seeds[i : i + n])
            wins += int(vec.step(act(obs, seeds[i : i + n]))[1].sum())
        return wins

    for name, run_pass in (("single", single_pass), ("vector", vector_pass)):
        run_pass()  # fills the per-scene caches (worlds, clean views)
        rates, cpu = [], []
        for _ in range(args.repeats):
            t, c = time.perf_counter(), time.process_time()
            wins = run_pass()
            rates.append(len(seeds) / (time.perf_counter() - t))
            cpu.append((time.process_time() - c) / len(seeds))
        out[name] = {
            "attempts_per_s": statistics.median(rates),
            "cpu_s_per_attempt": statistics.median(cpu),
            "successes": wins,
        }
    out["speedup"] = out["vector"]["attempts_per_s"] / out["single"]["attempts_per_s"]
    return out
