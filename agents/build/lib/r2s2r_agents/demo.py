"""The whole Real2Sim2Real loop on one shipped scene, top to bottom (``r2s2r demo``).

observe and reconstruct with ConvONet -> label grasps in the replica -> train CGN and VGN on a
short schedule -> evaluate both in the original scene and in a rearranged one -> report.md
with a table and pictures (the scene above its replica, and each network's grasps).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

import numpy as np

from r2s2r_agents import evaluate as ev
from r2s2r_agents import pipeline
from r2s2r_agents.report import markdown_table, pm, write_atomic


@dataclass
class DemoArgs:
    """The demo's settings; the defaults finish in about ten minutes on two cores (568 s on the
    shipped test_0000, with CGN and VGN training side by side for 425 s of it)."""

    scenes: str
    out: str
    scene_id: str = "test_0000"
    seed: int = 0
    candidates: int = 600
    trials: int = 5
    cgn_steps: int = 300
    vgn_steps: int = 150
    grasps_per_object: int = 2
    rearranged_seeds: int = 2


#: The sizes of ``r2s2r demo --quick``: the whole loop's wiring in about a minute.
QUICK = {"candidates": 60, "trials": 2, "cgn_steps": 3, "vgn_steps": 2}


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run(args: DemoArgs) -> dict:
    """Runs the loop and writes ``args.out/report.md``; returns the summary table rows."""
    from r2s2r import reconstruct

    os.makedirs(args.out, exist_ok=True)
    work = pipeline.Work(os.path.join(args.out, "work"))
    scene = os.path.join(args.scenes, f"{args.scene_id}.json")
    if not os.path.exists(scene):
        raise FileNotFoundError(f"--scene-id: {scene} does not exist")
    times: dict[str, float] = {}

    t = time.perf_counter()
    _say(f"[1/5] observe {args.scene_id} (6 SimKinect cameras) and reconstruct it with ConvONet + MISE")
    rep = pipeline.replica(work, scene, "convonet", seed=args.seed)
    reconstruct.show_replica(scene, rep, os.path.join(args.out, "replica.png"))
    times["reconstruct"] = time.perf_counter() - t

    t = time.perf_counter()
    _say(f"[2/5] label {args.candidates} candidates x {args.trials} noisy trials in the replica")
    settings = pipeline.LabelSettings(candidates=args.candidates, trials=args.trials, seed=args.seed)
    label_file = pipeline.labels(work, rep, settings)
    times["label"] = time.perf_counter() - t

    t = time.perf_counter()
    steps = {"cgn": args.cgn_steps, "vgn": args.vgn_steps}
    _say(f"[3/5] train CGN ({steps['cgn']} steps) and VGN ({steps['vgn']} steps) on the replica's labels, side by side")
    jobs = [(net, [label_file], {"steps": n, "seed": args.seed}) for net, n in steps.items()]
    trained = dict(zip(steps, pipeline.train_side_by_side(work, jobs), strict=True))
    checkpoints = {net: ck for net, (ck, _) in trained.items()}
    alone = ", ".join(f"{net.upper()} {s:.0f} s" for net, (_, s) in trained.items())
    times[f"train CGN and VGN ({alone})"] = time.perf_counter() - t

    t = time.perf_counter()
    _say("[4/5] evaluate in the original scene and in rearranged ones")
    results = {}
    variants = [("original", [args.seed]), ("rearranged", list(range(args.seed, args.seed + args.rearranged_seeds)))]
    policies = {net.upper(): (net, pipeline.policy(net, ck)) for net, ck in checkpoints.items()}
    policies["replica labels (no network)"] = ("labels", pipeline.labels_policy(label_file))
    pictures = {}
    for name, (net, pol) in policies.items():
        for variant, seeds in variants:
            if name.startswith("replica labels") and variant != "original":
                continue  # the labels' poses belong to the original arrangement
            e = ev.EvalArgs(
                scenes=args.scenes,
                scene_ids=[args.scene_id],
                variant=variant,
                seeds=seeds,
                grasps_per_object=args.grasps_per_object,
                collision_filter=pipeline.PLANNED[net],
            )
            pictures[(name, variant)] = {}
            results[(name, variant)] = ev.evaluate(pol, e, pictures[(name, variant)])
    times["evaluate"] = time.perf_counter() - t

    _say("[5/5] report")
    for (name, variant), preds in pictures.items():
        if variant == "original" and not name.startswith("replica"):
            _draw(scene, os.path.join(args.out, f"grasps_{name.lower()}.png"), preds, results[(name, variant)])
    table = []
    for (name, variant), rows in results.items():
        s = ev.summary(rows)
        table.append({"policy": name, "variant": variant, "success": s["success"], **s})
    write_atomic(os.path.join(args.out, "report.md"), _report(args, rep, label_file, table, times))
    return {"table": table, "times": times}


def _draw(scene: str, out: str, predictions: dict, rows: list[dict]) -> None:
    """The executed grasps of the first episode over the scene: green succeeded, red failed."""
    from r2s2r import sensing

    first = [r for r in rows if r["seed"] == rows[0]["seed"] and r["failure_reason"] != "no_grasp"]
    poses, widths, ok = [], [], []
    for r in first:
        pred = predictions[(r["scene"], r["seed"])]
        i = ev.ranked(pred, r["object_id"])[r["rank"]]
        poses.append(pred["poses"][i])
        widths.append(pred["widths"][i])
        ok.append(1.0 if r["success"] else 0.0)
    if poses:
        sensing.show_grasps(scene, out, np.stack(poses), widths, ok)


def _report(args: DemoArgs, rep: str, label_file: str, table: list[dict], times: dict) -> str:
    from r2s2r.label import load_labels

    d = load_labels(label_file)
    lines = [
        "# r2s2r demo: Real2Sim2Real on one scene",
        "",
        f"Scene `{args.scene_id}` of `{args.scenes}`, seed {args.seed}. Total {sum(times.values()):.0f} s.",
        "",
        "## Real2Sim: the scene (top) and its ConvONet replica (bottom)",
        "",
        "![replica](replica.png)",
        "",
        f"Replica: `{os.path.relpath(rep, args.out)}`.",
        "",
        "## Labels in the replica",
        "",
        f"{len(d['labels'])} candidates x {d['trial_success'].shape[1]} noisy trials with the "
        f"{d['gripper']} gripper; {int(d['labels'].sum())} positive at mean success >= 0.7.",
        "",
        "## Sim2Real: grasp success in the original scene and in rearranged ones",
        "",
        f"Each visible object gets the policy's best {args.grasps_per_object} grasps on it, each executed once "
        "with planner noise; mean (std) over episodes.",
        "",
    ]
    header = ["policy", "variant", "attempts", "success", "bottle", "bowl", "can", "mug", "failures"]
    rows = []
    for r in table:
        cats = r["categories"]
        fails = ", ".join(f"{k} {v}" for k, v in r["reasons"].items() if k != "success")
        rows.append(
            [r["policy"], r["variant"], r["attempts"], pm(r["success"])]
            + [pm(cats.get(c, (float("nan"), 0.0))) for c in ["bottle", "bowl", "can", "mug"]]
            + [fails or "-"]
        )
    lines.append(markdown_table(header, rows))
    for net in ("cgn", "vgn"):
        if os.path.exists(os.path.join(args.out, f"grasps_{net}.png")):
            title = f"### {net.upper()}'s executed grasps (green held, red failed)"
            lines += [title, "", f"![{net}](grasps_{net}.png)", ""]
    lines += ["## Time per stage (s)", "", markdown_table(["stage", "s"], [[k, f"{v:.1f}"] for k, v in times.items()])]
    return "\n".join(lines) + "\n"
