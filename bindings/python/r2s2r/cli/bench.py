"""``r2s2r bench``: release-build timings of each stage, as medians."""

from __future__ import annotations

import json


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time a stage (release build, medians)",
        description="Times a stage of the pipeline in the release build and prints medians as JSON.",
    )
    p.add_argument("what", choices=["objects"], help="objects: build the 546-object set; sample+settle a scene")
    p.add_argument("--repeats", type=int, default=5, help="timed repetitions (default 5)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import _r2s2r

    print(json.dumps(json.loads(_r2s2r.bench_objects(args.repeats, args.seed)), indent=2))
    return 0
