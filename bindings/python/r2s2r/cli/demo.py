"""``r2s2r demo``: the main job on the shipped default, as far as the loop exists today."""

from __future__ import annotations

import os


def add_parser(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the loop on the shipped default scenes",
        description="Runs what exists of the Real2Sim2Real loop on the shipped default: samples a test "
        "scene, saves it, prints a summary and writes a picture.",
    )
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--out", default="out/demo", help="output directory (default out/demo)")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import scenes
    from r2s2r.cli.scenes import print_summary

    os.makedirs(args.out, exist_ok=True)
    scene_dir = os.path.join(args.out, "scenes")
    out = scenes.generate("test", 1, args.seed, scene_dir)
    print(f"sampled and settled {len(out)} test scene into {scene_dir}")
    for s in out:
        print_summary(s)
    return 0
