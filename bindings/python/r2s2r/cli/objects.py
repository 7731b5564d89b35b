"""``r2s2r objects``: the procedural object set."""

from __future__ import annotations

import json


def add_parser(sub) -> None:
    p = sub.add_parser(
        "objects",
        help="the object set: generate recipes, import real meshes",
        description="The object set: 546 procedural bottles, bowls, cans and mugs, split into disjoint "
        "train and test objects. Recipes (shape parameters) are stored, meshes are built on demand.",
    )
    verbs = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    g = verbs.add_parser("generate", help="build every object and write the recipe file")
    g.add_argument("--seed", type=int, default=0, help="seed of the set (default 0)")
    g.add_argument("--out", default="objects.json", help="recipe file to write (default objects.json)")
    g.set_defaults(run=run_generate)


def run_generate(args) -> int:
    from r2s2r import objects

    counts = objects.generate(args.seed, args.out)
    print(f"wrote {args.out}")
    print(json.dumps(counts, indent=2))
    return 0
