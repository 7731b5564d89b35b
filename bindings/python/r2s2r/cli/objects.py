"""``r2s2r objects``: the procedural object set."""

from __future__ import annotations

import json

from r2s2r.cli import args


def add_parser(sub) -> None:
    p = sub.add_parser(
        "objects",
        help="the object set: generate recipes, import real meshes",
        description="The object set: 546 procedural bottles, bowls, cans and mugs, split into disjoint "
        "train and test objects. Recipes (shape parameters) are stored, meshes are built on demand.",
    )
    verbs = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    g = verbs.add_parser("generate", help="build every object and write the recipe file")
    g.add_argument("--seed", type=args.seed, default=0, help="seed of the set (default 0)")
    g.add_argument("--out", default="objects.json", help="recipe file to write (default objects.json)")
    g.set_defaults(run=run_generate)

    i = verbs.add_parser(
        "import",
        help="import a real mesh (OBJ, STL, PLY) as an object",
        description="Reads a scanned or modelled mesh, converts it to metres and z-up, repairs it "
        "(welds vertices, drops slivers and debris, fills small holes, fixes orientation), recentres it "
        "on the table frame and convex-decomposes it. Writes OUT/ID.json with ID.ply and ID.parts.ply.",
    )
    i.add_argument("path", help="mesh file: .obj, .stl (binary or ASCII) or .ply")
    i.add_argument("--category", required=True, help="bottle, bowl, can or mug")
    i.add_argument(
        "--scale", type=args.positive, default=1.0, help="factor to metres: 0.01 for cm, 0.001 for mm (default 1)"
    )
    i.add_argument("--up", choices=["y", "z"], default="z", help="the file's up axis (default z)")
    i.add_argument("--id", default=None, help="object id (default: the file name)")
    i.add_argument("--density", type=args.positive, default=500.0, help="kg/m^3 (default 500)")
    i.add_argument("--friction", type=args.positive, default=0.8, help="Coulomb friction (default 0.8)")
    i.add_argument("--out", required=True, help="output directory")
    i.set_defaults(run=run_import)


def run_generate(args) -> int:
    from r2s2r import objects

    counts = objects.generate(args.seed, args.out)
    print(f"wrote {args.out}")
    print(json.dumps(counts, indent=2))
    return 0


def run_import(args) -> int:
    from r2s2r import objects

    r = objects.import_mesh(
        args.path,
        args.category,
        args.out,
        scale=args.scale,
        up=args.up,
        id=args.id,
        density=args.density,
        friction=args.friction,
    )
    x, y, z = r["extent_m"]
    print(
        f"wrote {r['file']}: {r['category']} {r['id']}, {x * 100:.1f} x {y * 100:.1f} x {z * 100:.1f} cm, "
        f"{r['mass_kg'] * 1000:.0f} g, {r['triangles']} triangles, {r['hulls']} convex hulls"
    )
    print(f"repair: {r['repair']}")
    return 0
