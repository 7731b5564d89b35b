"""``r2s2r demo``: the whole Real2Sim2Real loop on one shipped scene (``agents/demo.py``)."""

from __future__ import annotations

import glob
import os
import time


def add_parser(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the whole loop on a shipped default scene",
        description="Observes a shipped test scene with six SimKinect depth cameras, reconstructs it with "
        "ConvONet + MISE into a replica, labels grasps in the replica by noisy physics trials, trains "
        "Contact-GraspNet and VGN on those labels, evaluates both in the original scene and in rearranged "
        "ones, and writes OUT/report.md with the table and pictures. About ten minutes on two cores; stages "
        "are cached under OUT/work, so a rerun is quick.",
    )
    p.add_argument("--scenes", default=None, help="scene directory (default: the shipped scenes/default)")
    p.add_argument("--scene-id", default="test_0000", help="the scene to run on (default test_0000)")
    p.add_argument("--candidates", type=int, default=600, help="grasp candidates labelled (default 600)")
    p.add_argument("--trials", type=int, default=5, help="noisy trials per candidate (default 5)")
    p.add_argument("--cgn-steps", type=int, default=300, help="CGN training steps (default 300)")
    p.add_argument("--vgn-steps", type=int, default=150, help="VGN training steps (default 150)")
    p.add_argument("--seed", type=int, default=0, help="seed of every stage (default 0)")
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo)")
    p.set_defaults(run=run)


def shipped_scenes() -> str:
    """The shipped default scene set: ``$R2S2R_SCENES`` or ``scenes/default`` of the checkout."""
    env = os.environ.get("R2S2R_SCENES")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    for up in range(2, 7):
        root = os.path.join(here, *[".."] * up)
        cand = os.path.normpath(os.path.join(root, "scenes", "default"))
        if glob.glob(os.path.join(cand, "*.json")):
            return cand
    raise FileNotFoundError("scenes/default: no shipped scenes found; pass --scenes DIR or set R2S2R_SCENES")


def run(args) -> int:
    from r2s2r.reconstruct import import_agents

    import_agents()
    from agents.demo import DemoArgs
    from agents.demo import run as run_demo

    t0 = time.perf_counter()
    result = run_demo(
        DemoArgs(
            scenes=args.scenes or shipped_scenes(),
            out=args.out,
            scene_id=args.scene_id,
            seed=args.seed,
            candidates=args.candidates,
            trials=args.trials,
            cgn_steps=args.cgn_steps,
            vgn_steps=args.vgn_steps,
        )
    )
    print(f"{'policy':<30} {'variant':<11} {'attempts':>8}  success")
    for r in result["table"]:
        m, s = r["success"]
        print(f"{r['policy']:<30} {r['variant']:<11} {r['attempts']:>8}  {m:.2f} ({s:.2f})")
    print(f"wrote {os.path.join(args.out, 'report.md')} ({time.perf_counter() - t0:.0f} s)")
    return 0
