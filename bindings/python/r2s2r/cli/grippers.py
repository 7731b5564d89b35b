"""``r2s2r grippers``: plug in a new gripper: import its URDF, look at it, check it."""

from __future__ import annotations

import json
import sys

from r2s2r.cli import args


def _pair(text: str) -> tuple[str, str]:
    name, sep, folder = text.partition("=")
    if not sep or not name or not folder:
        raise ValueError(f"--package: value {text!r}: expected NAME=DIR")
    return name, folder


def add_parser(sub) -> None:
    p = sub.add_parser(
        "grippers",
        help="plug in a new gripper: import a URDF, draw it, check it",
        description="A gripper is a folder with one URDF and a manifest.json. `import` makes one from a "
        "manufacturer's URDF (an arm-plus-hand file included); `show` draws it; `check` compares it with "
        "the shipped gripper of the nearest size. A gripper folder (or its URDF file) works wherever a "
        "gripper name does (`--gripper`, `gym.make(..., gripper=...)`).",
    )
    verbs = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    ls = verbs.add_parser("list", help="the shipped grippers, with opening and force")
    ls.set_defaults(run=run_list)

    i = verbs.add_parser(
        "import",
        help="make a gripper folder from a URDF, with nothing written by hand",
        description="Finds the hand (the lowest link above a drive joint and the finger joints that mimic it; "
        "--root to choose among several), resolves package:// and relative mesh URIs, copies the collision "
        "meshes, skips elements of unknown XML namespaces with a note, and derives the manifest by forward "
        "kinematics on the collision geometry: drive joint and its open and closed values, the fingertip links, "
        "closing and approach axes, opening, TCP (between the pads, 1 cm behind the tips) and grip force. "
        "Every derived value is written with how it was found (manifest.json, 'derivation'); any can be "
        "overridden below.",
    )
    i.add_argument("urdf", help="the URDF file")
    i.add_argument("--out", required=True, help="gripper folder to write (written whole, or not at all)")
    args.add_overwrite(i)
    i.add_argument("--root", default=None, help="the hand's root link (default: found)")
    i.add_argument(
        "--package",
        action="append",
        type=_pair,
        default=[],
        metavar="NAME=DIR",
        help="folder of ROS package NAME for package://NAME/... URIs (repeatable; default: found above the URDF)",
    )
    i.add_argument("--name", default=None, help="gripper name (default: the URDF's robot name)")
    i.add_argument(
        "--tcp", type=args.finite, nargs=3, default=None, metavar=("X", "Y", "Z"), help="TCP in the root link, m"
    )
    i.add_argument("--approach", type=args.finite, nargs=3, default=None, metavar=("X", "Y", "Z"), help="approach axis")
    i.add_argument("--closing", type=args.finite, nargs=3, default=None, metavar=("X", "Y", "Z"), help="closing axis")
    i.add_argument("--open-value", type=args.finite, default=None, help="drive joint value fully open")
    i.add_argument("--closed-value", type=args.finite, default=None, help="drive joint value fully closed")
    i.add_argument("--max-width", type=args.positive, default=None, help="opening, m")
    i.add_argument("--force", type=args.positive, default=None, help="grip force per pad, N")
    i.add_argument("--fingers", nargs=2, default=None, metavar=("LEFT", "RIGHT"), help="the two fingertip links")
    i.set_defaults(run=run_import)

    s = verbs.add_parser("show", help="draw a gripper open and closed, with its TCP and axes")
    s.add_argument("gripper", help="gripper folder, URDF file or shipped name")
    s.add_argument("--out", default="gripper.png", help="PNG to write (default gripper.png)")
    s.add_argument("--size", type=args.count, default=None, help="picture side, pixels (default: the core's)")
    s.set_defaults(run=run_show)

    c = verbs.add_parser(
        "check",
        help="can-grasp trials and a small labelling run, beside the shipped gripper of the nearest size",
        description="Runs the standard can grasps (3 cans alone and in clutter, top-down and from the side, "
        "each 3 times under planner noise) and labels 60 candidates on a shipped scene, for the gripper and "
        "for the shipped gripper nearest to it in opening. Prints a table; the last line is one JSON object "
        "with success, reference and reference_success. Exits 2 with the reason when the gripper cannot be "
        "checked (it does not load, or its manifest disagrees with its URDF).",
    )
    c.add_argument("gripper", help="gripper folder, URDF file or shipped name")
    c.add_argument("--scene", default=None, help="scene file to label (default: the shipped test_0000)")
    c.add_argument("--seed", type=args.seed, default=0, help="seed of the trials and the labelling (default 0)")
    c.set_defaults(run=run_check)


def run_list(args) -> int:
    from r2s2r import grippers
    from r2s2r.sim import load_gripper

    for name in grippers.shipped_names():
        g = load_gripper(name)
        print(
            f"{name:14s} opening {g.max_width * 1000:5.1f} mm  force {g.grip_force:5.1f} N  "
            f"finger depth {g.finger_depth * 1000:4.1f} mm"
        )
    return 0


def run_import(args) -> int:
    from r2s2r import grippers

    overrides = {
        "name": args.name,
        "tcp_xyz": args.tcp,
        "approach_axis": args.approach,
        "closing_axis": args.closing,
        "open_value": args.open_value,
        "closed_value": args.closed_value,
        "max_width": args.max_width,
        "force": args.force,
        "finger_links": args.fingers,
    }
    r = grippers.import_urdf(
        args.urdf,
        args.out,
        root=args.root,
        packages=dict(args.package),
        overwrite=args.overwrite,
        **{k: v for k, v in overrides.items() if v is not None},
    )
    for note in r.notes:
        print(f"note: {note}")
    print(f"wrote {r.out}: {r.name}, hand below {r.hand_root}, {r.meshes} meshes")
    x, y, z = r.tcp_xyz
    print(
        f"  opening {r.max_width * 1000:.1f} mm, grip force {r.force:.1f} N, "
        f"finger depth {r.finger_depth * 1000:.1f} mm, TCP [{x:.4f}, {y:.4f}, {z:.4f}] m in {r.hand_root}, "
        f"drive {r.drive_joint}"
    )
    for field, how in r.derivation.items():
        print(f"  {field}: {how}")
    print(f"check it with: r2s2r grippers check {r.out}")
    return 0


def run_show(args) -> int:
    from r2s2r import grippers

    if args.size is None:
        grippers.show(args.gripper, args.out)
    else:
        grippers.show(args.gripper, args.out, args.size)
    print(
        f"wrote {args.out}: open (top) and closed (bottom), front (left) and side (right); "
        "TCP red dot, x red, y green, z blue"
    )
    return 0


def run_check(args) -> int:
    from r2s2r import grippers

    print("running the standard can grasps and a 60-candidate labelling run for both grippers ...", file=sys.stderr)
    r = grippers.check(args.gripper, args.scene, args.seed)
    g, ref = r.gripper, r.reference
    head = (
        f"{'gripper':16s} {'opening mm':>10s} {'force N':>8s} {'depth mm':>9s} {'can success':>12s} {'positives':>10s}"
    )
    print(head)
    for row in (g, ref):
        print(
            f"{row['name'][:16]:16s} {row['max_width'] * 1000:10.1f} {row['force']:8.1f} "
            f"{row['finger_depth'] * 1000:9.1f} {row['success']:12.2f} {row['positives']:4d} / {row['candidates']:<4d}"
        )
    ratio = g["success"] / ref["success"] if ref["success"] > 0 else float("nan")
    print(f"success ratio {ratio:.2f} against the shipped {ref['name']} (scene {r.scene})")
    print(
        json.dumps(
            {
                "gripper": g["name"],
                "success": g["success"],
                "positives": g["positives"],
                "candidates": g["candidates"],
                "reference": ref["name"],
                "reference_success": ref["success"],
                "reference_positives": ref["positives"],
                "ratio": ratio,
            }
        )
    )
    return 0
