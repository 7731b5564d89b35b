"""``r2s2r demo``: the whole Real2Sim2Real loop on one shipped scene (``r2s2r_agents.demo``)."""

from __future__ import annotations

import os
import time

from r2s2r.cli import args


def add_parser(sub) -> None:
    from dataclasses import fields

    from r2s2r_agents.demo import QUICK, DemoArgs

    d = {f.name: f.default for f in fields(DemoArgs)}
    p = sub.add_parser(
        "demo",
        help="run the whole loop on a shipped default scene",
        description="Observes a shipped test scene with six SimKinect depth cameras, reconstructs it with "
        "ConvONet + MISE into a replica, labels grasps in the replica by noisy physics trials, trains "
        "Contact-GraspNet and VGN on those labels, evaluates both in the original scene and in rearranged "
        "ones, and writes OUT/report.md with the table and pictures. About six minutes on two cores; stages "
        "are cached under OUT/work, so a rerun is quick.",
    )
    p.add_argument("--scenes", default=None, help="scene directory (default: the shipped default scenes)")
    p.add_argument("--scene-id", default=d["scene_id"], help=f"the scene to run on (default {d['scene_id']})")
    p.add_argument(
        "--candidates", type=args.count, default=None, help=f"grasp candidates labelled (default {d['candidates']})"
    )
    p.add_argument(
        "--trials", type=args.count, default=None, help=f"noisy trials per candidate (default {d['trials']})"
    )
    p.add_argument("--cgn-steps", type=args.count, default=None, help=f"CGN training steps (default {d['cgn_steps']})")
    p.add_argument("--vgn-steps", type=args.count, default=None, help=f"VGN training steps (default {d['vgn_steps']})")
    p.add_argument(
        "--quick",
        action="store_true",
        help="the wiring check's size, about a minute: " + ", ".join(f"{k} {v}" for k, v in QUICK.items()),
    )
    p.add_argument("--seed", type=args.seed, default=d["seed"], help=f"seed of every stage (default {d['seed']})")
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo)")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import shipped
    from r2s2r_agents.demo import QUICK, DemoArgs
    from r2s2r_agents.demo import run as run_demo

    t0 = time.perf_counter()
    sizes = {
        **(QUICK if args.quick else {}),
        **{k: v for k in ("candidates", "trials", "cgn_steps", "vgn_steps") if (v := getattr(args, k)) is not None},
    }
    result = run_demo(
        DemoArgs(
            scenes=args.scenes or os.fspath(shipped.scenes()),
            out=args.out,
            scene_id=args.scene_id,
            seed=args.seed,
            **sizes,
        )
    )
    print(f"{'policy':<30} {'variant':<11} {'attempts':>8}  success")
    for r in result["table"]:
        m, s = r["success"]
        print(f"{r['policy']:<30} {r['variant']:<11} {r['attempts']:>8}  {m:.2f} ({s:.2f})")
    print(f"wrote {os.path.join(args.out, 'report.md')} ({time.perf_counter() - t0:.0f} s)")
    return 0
