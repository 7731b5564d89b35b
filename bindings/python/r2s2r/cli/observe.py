"""``r2s2r observe``: posed depth images and instance masks of a scene."""

from __future__ import annotations

from r2s2r.cli import args


def add_parser(sub) -> None:
    from r2s2r._r2s2r import CAMERA_RIGS, MAX_CAMERAS, NOISE_MODELS, CameraRig, ObserveParams

    p = sub.add_parser(
        "observe",
        help="render noisy posed depth and instance masks of a scene",
        description="Renders metric depth (float32, metres, 0 = no measurement) and instance masks "
        "(0 background, 65535 table, i+1 object i) from posed cameras looking at the table centre, adds "
        "depth-camera noise, and writes depth, masks, intrinsics and extrinsics to an .npz.",
    )
    p.add_argument("scene", help="a scene .json file")
    rig, o = CameraRig(), ObserveParams()
    p.add_argument(
        "--cameras",
        type=args.bounded(1, MAX_CAMERAS),
        default=rig.count,
        help=f"cameras on the rig (default {rig.count})",
    )
    p.add_argument("--rig", choices=CAMERA_RIGS, default=rig.kind, help=f"camera layout (default {rig.kind})")
    p.add_argument("--radius", type=args.positive, default=rig.radius, help=f"rig radius, m (default {rig.radius})")
    p.add_argument("--height", type=args.positive, default=rig.height, help=f"camera height, m (default {rig.height})")
    noise = o.noise["kind"]
    p.add_argument(
        "--noise",
        choices=NOISE_MODELS,
        default=noise,
        help=f"depth noise (default {noise}, as ObserveParams; kinect is SimKinect, the paper's sensor)",
    )
    p.add_argument("--level", type=args.finite, default=o.level, help=f"noise level, 0 = none (default {o.level})")
    p.add_argument("--seed", type=args.seed, default=o.seed, help=f"noise seed (default {o.seed})")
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
