"""``r2s2r demo``: the main job on the shipped default, as far as the loop exists today.

Today that is: sample and settle a test scene, draw it, observe the shipped default scene
with SimKinect noise from six posed cameras, and write ``report.md`` beside the pictures.
"""

from __future__ import annotations

import glob
import os
import time


def add_parser(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="run the loop on the shipped default scenes",
        description="Runs what exists of the Real2Sim2Real loop on the shipped default (scenes/default): "
        "samples and settles a test scene, observes the shipped scene with noisy posed depth cameras, "
        "draws both, and writes OUT/report.md.",
    )
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--scenes", default=None, help="scene directory (default: the shipped scenes/default)")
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
    from r2s2r import scenes, sensing
    from r2s2r.cli.scenes import print_summary

    os.makedirs(args.out, exist_ok=True)
    lines = ["# r2s2r demo", ""]
    t0 = time.perf_counter()

    sampled_dir = os.path.join(args.out, "sampled")
    sampled = scenes.generate("test", 1, args.seed, sampled_dir)
    t_sample = time.perf_counter() - t0
    print(f"sampled and settled a test scene into {sampled_dir} ({t_sample:.2f} s)")
    for s in sampled:
        print_summary(s)
    sampled_png = os.path.join(args.out, "sampled.png")
    sensing.show(os.path.join(sampled_dir, sampled[0]["id"] + ".json"), sampled_png)
    print(f"wrote {sampled_png}")

    src = args.scenes or shipped_scenes()
    first = sorted(glob.glob(os.path.join(src, "*.json")))[0]
    default = scenes.describe(first)
    default_png = os.path.join(args.out, "default.png")
    sensing.show(first, default_png)
    obs_path = os.path.join(args.out, "observation.npz")
    t1 = time.perf_counter()
    obs = sensing.observe(first, obs_path, cameras=6, noise="kinect", seed=args.seed)
    t_obs = time.perf_counter() - t1
    arrays = sensing.load(obs_path)
    print(f"observed {default['id']} from {obs['views']} cameras with SimKinect noise: {obs_path} ({t_obs:.2f} s)")

    lines += [
        "What exists of the Real2Sim2Real loop today: the object set, scene sampling and settling in "
        "rapier, and posed noisy depth observation. Reconstruction, grasp labelling and the networks follow.",
        "",
        f"## Sampled test scene `{sampled[0]['id']}` (seed {args.seed}, {t_sample:.2f} s with set-up)",
        "",
        "![sampled](sampled.png)",
        "",
        "| object | category | mass (g) | x (m) | y (m) |",
        "|---|---|---|---|---|",
    ]
    for o in sampled[0]["objects"]:
        lines.append(
            f"| {o['object']} | {o['category']} | {o['mass'] * 1000:.0f} | {o['position'][0]:+.3f} | "
            f"{o['position'][1]:+.3f} |"
        )
    depth, masks = arrays["depth"], arrays["masks"]
    lines += [
        "",
        f"## Shipped default scene `{default['id']}` observed",
        "",
        "![default](default.png)",
        "",
        f"{obs['views']} cameras on a ring (radius 0.6 m, height 0.5 m), {obs['width']}x{obs['height']}, "
        f"SimKinect noise, seed {args.seed}: {t_obs:.2f} s. Depth {tuple(depth.shape)} {depth.dtype}, "
        f"masks {tuple(masks.shape)} {masks.dtype}.",
        "",
        "| view | valid depth pixels | object pixels |",
        "|---|---|---|",
    ]
    for k in range(depth.shape[0]):
        m = masks[k]
        lines.append(f"| {k} | {int((depth[k] > 0).sum())} | {int(((m > 0) & (m < 65535)).sum())} |")
    report = os.path.join(args.out, "report.md")
    tmp = report + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, report)
    print(f"wrote {report}")
    return 0
