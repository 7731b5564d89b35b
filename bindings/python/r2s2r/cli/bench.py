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
        choices=["objects", "can-grasp", "sensing"],
        help="objects: build the 546-object set; sample+settle a scene. "
        "can-grasp: the peers' standard can-grasp trial (one JSON line, as shared/bench/peers). "
        "sensing: the sensing peers' tasks on their shared input (JSON lines, as shared/bench/sensing)",
    )
    p.add_argument("--repeats", type=int, default=5, help="objects: timed repetitions (default 5)")
    p.add_argument("--seed", type=int, default=0, help="objects: seed (default 0)")
    p.add_argument("--trials", type=int, default=20, help="can-grasp: timed trials per variant (default 20)")
    p.add_argument("--warmup", type=int, default=3, help="can-grasp, sensing: untimed repetitions first (default 3)")
    p.add_argument("--input", default=None, help="sensing: the shared input folder (shared/bench/sensing/input)")
    p.add_argument("--reps", type=int, default=20, help="sensing: timed repetitions per task (default 20)")
    p.add_argument("--threads", type=int, default=1, help="sensing: rayon threads (default 1)")
    p.add_argument("--tasks", default="", help="sensing: comma-separated subset of tasks (default: all)")
    p.add_argument("--save-depth", default=None, help="sensing: write the rendered depth (V,H,W) float32 .npy here")
    p.add_argument("--save-seg", default=None, help="sensing: write the segmentation (V,H,W) int16 .npy here")
    p.add_argument("--label", default="default", help="can-grasp: configuration name in the JSON line")
    p.add_argument("--variant", choices=["single", "clutter", "both"], default="both", help="can-grasp variant")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import _r2s2r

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
    print(json.dumps(json.loads(_r2s2r.bench_objects(args.repeats, args.seed)), indent=2))
    return 0
