"""``r2s2r observe``: posed depth images and instance masks of a scene."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser(
        "observe",
        help="render noisy posed depth and instance masks of a scene",
        description="Renders metric depth (float32, metres, 0 = no measurement) and instance masks "
        "(0 background, 65535 table, i+1 object i) from posed cameras looking at the table centre, adds "
        "depth-camera noise, and writes depth, masks, intrinsics and extrinsics to an .npz.",
    )
    p.add_argument("scene", help="a scene .json file")
    p.add_argument("--cameras", type=int, default=6, help="cameras on the rig (default 6)")
    p.add_argument("--rig", choices=["ring", "hemisphere", "side"], default="ring", help="camera layout (default ring)")
    p.add_argument("--radius", type=float, default=0.6, help="rig radius, m (default 0.6)")
    p.add_argument("--height", type=float, default=0.5, help="camera height, m (default 0.5)")
    p.add_argument(
        "--noise", choices=["none", "kinect", "gamma"], default="kinect", help="depth noise (default kinect)"
    )
    p.add_argument("--level", type=float, default=1.0, help="noise level, 0 = none (default 1)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--out", required=True, help="the .npz to write (atomically)")
    p.set_defaults(run=run)


def run(args) -> int:
    from r2s2r import sensing

    r = sensing.observe(
        args.scene,
        args.out,
        cameras=args.cameras,
        noise=args.noise,
        level=args.level,
        seed=args.seed,
        rig=args.rig,
        radius=args.radius,
        height=args.height,
    )
    print(f"wrote {r['out']}: scene {r['scene']}, {r['views']} views of {r['width']}x{r['height']}")
    print("valid depth pixels per view: " + ", ".join(str(v) for v in r["valid_pixels"]))
    return 0
