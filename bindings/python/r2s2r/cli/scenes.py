"""``r2s2r scenes``: sample, rearrange, inspect and draw tabletop scenes."""

from __future__ import annotations

from r2s2r.cli import args


def add_parser(sub) -> None:
    from r2s2r._r2s2r import MAX_OBJECTS, MAX_SCENE_COUNT, MIN_OBJECTS, PICTURE_SIZE

    p = sub.add_parser(
        "scenes",
        help="tabletop scenes: generate, rearrange, show, info",
        description="Tabletop scenes of 5-10 upright objects, placed by rejection sampling with exact "
        "collision tests and settled by rapier. One JSON file per scene, meshes in meshes/.",
    )
    verbs = p.add_subparsers(dest="action", metavar="ACTION", required=True)

    g = verbs.add_parser("generate", help="sample scenes from one split of the object set")
    g.add_argument("--split", choices=["train", "test"], default="test", help="object split (default test)")
    g.add_argument(
        "--count",
        type=args.bounded(1, MAX_SCENE_COUNT),
        default=None,
        help=f"number of scenes, at most {MAX_SCENE_COUNT} (default: 80 train, 30 test)",
    )
    g.add_argument("--seed", type=args.seed, default=0, help="scene seed (default 0)")
    g.add_argument("--object-seed", type=args.seed, default=0, help="seed of the object set (default 0)")
    g.add_argument(
        "--min-objects",
        type=args.natural,
        default=MIN_OBJECTS,
        help=f"fewest objects per scene (default {MIN_OBJECTS})",
    )
    g.add_argument(
        "--max-objects", type=args.count, default=MAX_OBJECTS, help=f"most objects per scene (default {MAX_OBJECTS})"
    )
    g.add_argument("--out", required=True, help="output directory (written whole, or not at all)")
    args.add_overwrite(g)
    g.set_defaults(run=run_generate)

    r = verbs.add_parser("rearrange", help="same objects, new poses (the paper's rearranged setting)")
    r.add_argument("dir", help="directory of scenes to rearrange")
    r.add_argument("--seed", type=args.seed, default=0, help="seed of the new poses (default 0)")
    r.add_argument("--out", required=True, help="output directory (written whole; never DIR itself)")
    args.add_overwrite(r)
    r.set_defaults(run=run_rearrange)

    s = verbs.add_parser("show", help="draw a scene (oblique and top views) as a PNG")
    s.add_argument("file", help="a scene .json file")
    s.add_argument("--out", required=True, help="the .png to write")
    w, h = PICTURE_SIZE
    s.add_argument("--width", type=args.count, default=w, help=f"width of each view, pixels (default {w})")
    s.add_argument("--height", type=args.count, default=h, help=f"height of each view, pixels (default {h})")
    s.set_defaults(run=run_show)

    i = verbs.add_parser("info", help="validate a scene file and print its objects")
    i.add_argument("file", help="a scene .json file")
    i.set_defaults(run=run_info)


def print_summary(s: dict) -> None:
    cats: dict[str, int] = {}
    for o in s["objects"]:
        cats[o["category"]] = cats.get(o["category"], 0) + 1
    mix = ", ".join(f"{n} {c}" for c, n in sorted(cats.items()))
    print(f"  {s['id']}: {len(s['objects'])} objects ({mix})")


def run_generate(args) -> int:
    from r2s2r import scenes

    count = args.count if args.count is not None else (80 if args.split == "train" else 30)
    out = scenes.generate(
        args.split,
        count,
        args.seed,
        args.out,
        object_seed=args.object_seed,
        min_objects=args.min_objects,
        max_objects=args.max_objects,
        overwrite=args.overwrite,
    )
    print(f"wrote {len(out)} {args.split} scenes to {args.out}")
    for s in out:
        print_summary(s)
    return 0


def run_rearrange(args) -> int:
    from r2s2r import scenes

    out = scenes.rearrange(args.dir, args.seed, args.out, overwrite=args.overwrite)
    print(f"wrote {len(out)} rearranged scenes to {args.out}")
    for s in out:
        print_summary(s)
    return 0


def run_info(args) -> int:
    from r2s2r import scenes

    s = scenes.describe(args.file)
    print(f"{args.file}: scene {s['id']}, source {s['source']['kind']}, seed {s['seed']}")
    for o in s["objects"]:
        x, y, z = o["position"]
        print(
            f"  {o['object']:<12} {o['category']:<7} {o['mass'] * 1000:7.1f} g  at ({x:+.3f}, {y:+.3f}, {z:+.3f}) m  "
            f"{o['triangles']} triangles, {o['parts']} convex parts"
        )
    return 0


def run_show(args) -> int:
    from r2s2r import sensing

    sensing.show(args.file, args.out, width=args.width, height=args.height)
    print(f"wrote {args.out}")
    return 0
