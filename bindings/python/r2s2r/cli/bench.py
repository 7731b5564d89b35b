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
        choices=["objects", "can-grasp"],
        help="objects: build the 546-object set; sample+settle a scene. "
        "can-grasp: the peers' standard can-grasp trial (one JSON line, as shared/bench/peers)",
    )
    p.add_argument("--repeats", type=int, default=5, help="objects: timed repetitions (default 5)")
    p.add_argument("--seed", type=int, default=0, help="objects: seed (default 0)")
    p.add_argument("--trials", type=int, default=20, help="can-grasp: timed trials per variant (default 20)")
    p.add_argument("--warmup", type=int, default=3, help="can-grasp: untimed trials first (default 3)")
    p.add_argument("--label", default="default", help="can-grasp: configuration name in the JSON line")
    p.add_argument("--variant", choices=["single", "clutter", "both"], default="both", help="can-grasp variant")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import _r2s2r

    if args.what == "can-grasp":
        from r2s2r.sim import bench_can_grasp

        for line in bench_can_grasp(args.variant, args.trials, args.warmup, args.label):
            print(line, flush=True)
        return 0
    print(json.dumps(json.loads(_r2s2r.bench_objects(args.repeats, args.seed)), indent=2))
    return 0
