"""``r2s2r bench``: release-build timings of each stage, as medians."""

from __future__ import annotations

import json
import os
import time


def add_parser(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="time a stage (release build, medians)",
        description="Times a stage of the pipeline in the release build and prints medians as JSON.",
    )
    p.add_argument(
        "what",
        choices=["objects", "can-grasp", "label"],
        help="objects: build the 546-object set; sample+settle a scene. "
        "can-grasp: the peers' standard can-grasp trial (one JSON line, as shared/bench/peers). "
        "label: label a 10-object scene (--candidates x --trials), beside VGN's PyBullet labeller estimated "
        "from the peers' per-trial CPU time (--peer-results)",
    )
    p.add_argument("--repeats", type=int, default=5, help="objects: timed repetitions (default 5)")
    p.add_argument("--seed", type=int, default=0, help="objects: seed (default 0)")
    p.add_argument("--trials", type=int, default=20, help="can-grasp: timed trials per variant (default 20)")
    p.add_argument("--warmup", type=int, default=3, help="can-grasp: untimed trials first (default 3)")
    p.add_argument("--label", default="default", help="can-grasp: configuration name in the JSON line")
    p.add_argument("--variant", choices=["single", "clutter", "both"], default="both", help="can-grasp variant")
    p.add_argument("--scene", default=None, help="label: scene to label (default: a 10-object test scene)")
    p.add_argument("--candidates", type=int, default=1000, help="label: candidates (default 1000)")
    p.add_argument("--label-trials", type=int, default=5, help="label: trials per candidate (default 5)")
    p.add_argument(
        "--peer-results",
        default=None,
        help="label: a peers' JSON-lines file (shared/bench/peers/results/runN.jsonl) for the PyBullet estimate",
    )
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import _r2s2r

    if args.what == "can-grasp":
        from r2s2r.sim import bench_can_grasp

        for line in bench_can_grasp(args.variant, args.trials, args.warmup, args.label):
            print(line, flush=True)
        return 0
    if args.what == "label":
        print(json.dumps(bench_label(args), indent=2))
        return 0
    print(json.dumps(json.loads(_r2s2r.bench_objects(args.repeats, args.seed)), indent=2))
    return 0


def ten_object_scene(seed: int) -> str:
    """A generated 10-object test scene in a temporary folder."""
    import tempfile

    from r2s2r import scenes

    out = tempfile.mkdtemp(prefix="r2s2r-bench-scene-")
    scenes.generate("test", 1, seed, out, min_objects=10, max_objects=10)
    return os.path.join(out, sorted(f for f in os.listdir(out) if f.endswith(".json"))[0])


def pybullet_trial_ms(path: str) -> float | None:
    """Median CPU ms per clutter trial of VGN's PyBullet configuration in a peers' results file."""
    for line in open(path):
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
