"""``r2s2r bench``: release-build timings of each stage, as medians."""

from __future__ import annotations

import json

from r2s2r.cli import args


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time a stage (release build, medians)",
        description="Times a stage of the pipeline in the release build and prints medians as JSON.",
    )
    p.add_argument(
        "what",
        choices=["objects", "can-grasp", "label", "ray", "env", "sensing", "reconstruct", "serve"],
        help="objects: build the 546-object set; sample+settle a scene. "
        "can-grasp: the peers' standard can-grasp trial (one JSON line, the peer harness's format). "
        "label: label a 10-object scene (--candidates x --label-trials), beside VGN's PyBullet labeller estimated "
        "from the peers' per-trial CPU time (--peer-results). "
        "ray: the same labelling run locally, then on a local Ray cluster of 1 and of 2 workers (--repeats runs "
        "each, median). "
        "env: grasp attempts per second through R2S2RGrasp (reset + step, observation included), "
        "single env vs the native vector env. "
        "sensing: the sensing peers' tasks on their shared input folder (JSON lines, the sensing harness's format). "
        "reconstruct: the replica of --scene (default the shipped test_0000) by --method (default convonet), "
        "observation, clouds, shape and VHACD with an empty decomposition cache each time; wall seconds per object "
        "(decomposition overlaps the next object's shape on a second thread) and each stage's own seconds. "
        "serve: a bounded load on `r2s2r serve` (a subprocess): --clients processes run --episodes point-cloud "
        "grasps each beside a client killed mid-episode and a stream of malformed requests; episodes per second "
        "against the faster in-process env, latencies, server memory, and whether every outcome equals the "
        "in-process env's and the server lived and freed every world (exits nonzero when not)",
    )
    p.add_argument(
        "--repeats", type=args.count, default=5, help="objects, env, ray, reconstruct: timed repetitions (default 5)"
    )
    p.add_argument("--seed", type=args.seed, default=0, help="objects: seed; serve: the first episode seed (default 0)")
    p.add_argument("--trials", type=args.count, default=20, help="can-grasp: timed trials per variant (default 20)")
    p.add_argument(
        "--warmup", type=args.natural, default=3, help="can-grasp, sensing: untimed repetitions first (default 3)"
    )
    p.add_argument("--input", default=None, help="sensing: the shared input folder (shared/bench/sensing/input)")
    p.add_argument("--reps", type=args.count, default=20, help="sensing: timed repetitions per task (default 20)")
    p.add_argument("--threads", type=args.count, default=1, help="sensing: rayon threads (default 1)")
    p.add_argument("--tasks", default="", help="sensing: comma-separated subset of tasks (default: all)")
    p.add_argument("--save-depth", default=None, help="sensing: write the rendered depth (V,H,W) float32 .npy here")
    p.add_argument("--save-seg", default=None, help="sensing: write the segmentation (V,H,W) int16 .npy here")
    p.add_argument("--label", default="default", help="can-grasp: configuration name in the JSON line")
    p.add_argument("--variant", choices=["single", "clutter", "both"], default="both", help="can-grasp variant")
    p.add_argument(
        "--scene", default=None, help="label, reconstruct: the scene (default: a 10-object test scene; test_0000)"
    )
    p.add_argument("--method", default="convonet", help="reconstruct: convonet, retrieval or hull (default convonet)")
    p.add_argument("--candidates", type=args.count, default=1000, help="label: candidates (default 1000)")
    p.add_argument("--label-trials", type=args.count, default=5, help="label: trials per candidate (default 5)")
    p.add_argument(
        "--peer-results",
        default=None,
        help="label: a results file of the peer harness (JSON lines) for the PyBullet estimate",
    )
    p.add_argument("--attempts", type=args.count, default=20, help="env: grasp attempts per timed pass (default 20)")
    p.add_argument("--num-envs", type=args.count, default=2, help="env: sub-envs of the native vector env (default 2)")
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
    p.add_argument("--clients", type=args.count, default=16, help="serve: client processes (default 16)")
    p.add_argument("--episodes", type=args.count, default=100, help="serve: episodes per client (default 100)")
    p.add_argument(
        "--timeout",
        type=args.finite,
        default=900,
        help="serve: seconds after which the run stops and reports what it has (default 900)",
    )
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import _r2s2r
    from r2s2r.bench import bench_env, bench_label, bench_ray, bench_reconstruct, bench_serve

    if args.what == "env":
        print(json.dumps(bench_env(args), indent=2))
        return 0
    if args.what == "serve":
        r = bench_serve(args)
        print(json.dumps(r, indent=2))
        if r["failures"]:
            raise SystemExit(f"r2s2r bench serve: {'; '.join(r['failures'])}")
        return 0
    if args.what == "sensing":
        from r2s2r.sensing import bench

        if args.input is None:
            raise SystemExit("r2s2r bench sensing: --input DIR is required (shared/bench/sensing/input)")
        tasks = [t for t in args.tasks.split(",") if t]
        for line in bench(
            args.input,
            reps=args.reps,
            warmup=args.warmup,
            threads=args.threads,
            tasks=tasks,
            save_depth=args.save_depth,
            save_seg=args.save_seg,
        ):
            print(line, flush=True)
        return 0
    if args.what == "can-grasp":
        from r2s2r.sim import bench_can_grasp

        for line in bench_can_grasp(args.variant, args.trials, args.warmup, args.label):
            print(line, flush=True)
        return 0
    if args.what == "label":
        print(json.dumps(bench_label(args), indent=2))
        return 0
    if args.what == "ray":
        print(json.dumps(bench_ray(args), indent=2))
        return 0
    if args.what == "reconstruct":
        print(json.dumps(bench_reconstruct(args), indent=2))
        return 0
    print(json.dumps(_r2s2r.bench_objects(args.repeats, args.seed), indent=2))
    return 0
