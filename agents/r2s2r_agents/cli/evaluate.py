"""``r2s2r evaluate``: score a trained grasp network (or a label file's grasps) in the original or
rearranged scenes through R2S2RGrasp (``agents/evaluate.py``)."""

from __future__ import annotations

import json
import os

from r2s2r.cli import args


def add_parser(sub) -> None:
    p = sub.add_parser(
        "evaluate",
        help="score a trained CGN/VGN (or a label file) in original or rearranged scenes",
        description="Each (scene, seed) episode is observed once with the labelling rig (6 ring cameras, "
        "640x480, SimKinect); the network's best grasps on each visible object are executed once each from "
        "the same state, with planner noise. Writes OUT/evaluation.csv (every attempt) and OUT/summary.json "
        "(mean and std over episodes, per category, failure reasons).",
    )
    p.add_argument("--network", choices=["cgn", "vgn", "labels"], required=True, help="what proposes the grasps")
    p.add_argument("--checkpoint", required=True, help="a CGN/VGN checkpoint, or a label .npz for --network labels")
    p.add_argument("--scenes", default=None, help="scene directory (default: the shipped scenes/default)")
    p.add_argument("--scene-ids", nargs="*", default=None, help="scenes to score (default all of --scenes)")
    p.add_argument("--variant", choices=["original", "rearranged"], default="original", help="default original")
    p.add_argument("--gripper", default="panda", help="the executing gripper (default panda)")
    p.add_argument("--seeds", type=args.seed, nargs="+", default=[0], help="episode seeds (default 0)")
    p.add_argument("--grasps-per-object", type=args.count, default=1, help="grasps executed per object (default 1)")
    p.add_argument(
        "--collision-filter",
        choices=["auto", "on", "off"],
        default="auto",
        help="drop grasps whose gripper passes through the observed cloud, as a planner would "
        "(auto: on for cgn, as the paper plans CGN's grasps with MPlib; off for vgn and labels)",
    )
    p.add_argument("--ray", default=None, metavar="local|auto|ADDRESS", help="one Ray task per episode (the same rows)")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import shipped
    from r2s2r_agents import evaluate as ev
    from r2s2r_agents import pipeline
    from r2s2r_agents.report import write_atomic, write_csv

    if not os.path.exists(args.checkpoint):
        raise FileNotFoundError(f"--checkpoint: {args.checkpoint} does not exist")
    if args.grasps_per_object < 1:
        raise ValueError(f"--grasps-per-object: {args.grasps_per_object} must be at least 1")
    e = ev.EvalArgs(
        scenes=args.scenes or os.fspath(shipped.scenes()),
        scene_ids=args.scene_ids or None,
        variant=args.variant,
        gripper=args.gripper,
        seeds=args.seeds,
        grasps_per_object=args.grasps_per_object,
        collision_filter=pipeline.PLANNED[args.network]
        if args.collision_filter == "auto"
        else args.collision_filter == "on",
    )
    if args.ray is not None:
        from r2s2r_agents import distributed

        rows = distributed.evaluate(args.network, args.checkpoint, e, address=args.ray)
    else:
        policy = (
            pipeline.labels_policy(args.checkpoint)
            if args.network == "labels"
            else pipeline.policy(args.network, args.checkpoint)
        )
        rows = ev.evaluate(policy, e)
    os.makedirs(args.out, exist_ok=True)
    write_csv(os.path.join(args.out, "evaluation.csv"), rows)
    s = ev.summary(rows)
    write_atomic(os.path.join(args.out, "summary.json"), json.dumps(s, indent=2) + "\n")
    m, sd = s["success"]
    print(f"{args.network} {args.variant}: success {m:.3f} ({sd:.3f}) over {s['attempts']} attempts; {s['reasons']}")
    return 0
