"""``r2s2r reconstruct``: the digital replica of an observed scene (Algorithm 1)."""

from __future__ import annotations

import sys

from r2s2r.cli import args


def add_parser(sub) -> None:
    from r2s2r._r2s2r import RECONSTRUCT_METHODS, RetrievalSource

    p = sub.add_parser(
        "reconstruct",
        help="build the replica of an observed scene (ConvONet + MISE, retrieval, hull or ground truth)",
        description="Fuses the observation's depth into per-object clouds (instance masks as segmentation), "
        "removes outliers, reconstructs each object (normalize, occupancy model, MISE, isosurface), places it by "
        "inverse normalization, decomposes it into convex pieces, and writes the replica in the scene format. "
        "Observations do not record their scene, so --scene names it (for categories, materials and --method gt).",
    )
    p.add_argument("obs", help="an observation .npz from `r2s2r observe`")
    p.add_argument("--scene", required=True, help="the observed scene's .json")
    p.add_argument("--method", choices=RECONSTRUCT_METHODS, default="convonet")
    p.add_argument("--checkpoint", default=None, help="ConvONet checkpoint (default: the shipped one)")
    p.add_argument("--train-scenes", default=None, help="retrieval database: objects of these scenes")
    per = RetrievalSource().per_category
    p.add_argument(
        "--per-category",
        type=args.count,
        default=None,
        help=f"retrieval database size without --train-scenes (default {per})",
    )
    p.add_argument(
        "--upsampling-steps", type=args.natural, default=None, help="MISE refinements of 32³ (default: the core's, 2)"
    )
    p.add_argument(
        "--threshold", type=args.fraction, default=None, help="occupancy probability of the surface (default 0.2)"
    )
    p.add_argument("--cache", default=None, help="convex decomposition cache directory")
    p.add_argument(
        "--allow-fallback",
        action="store_true",
        help="accept a replica in which the method built no object (each fell back to its convex hull)",
    )
    p.add_argument("--seed", type=args.seed, default=0, help="seed (reconstruction itself is deterministic; default 0)")
    p.add_argument("--out", required=True, help="REPLICA.json to write (meshes go beside it, in meshes/)")
    p.set_defaults(run=run)


def run(args) -> int:
    import os

    from r2s2r import _r2s2r, reconstruct

    inputs = [p for p in (args.scene, args.obs, args.checkpoint) if p]
    _r2s2r.refuse_inputs(args.out, inputs)
    out_dir = os.path.dirname(os.path.abspath(args.out))
    r = reconstruct.reconstruct(
        args.scene,
        out_dir,
        method=args.method,
        observation=args.obs,
        checkpoint=args.checkpoint,
        train_scenes=args.train_scenes,
        per_category=args.per_category,
        upsampling_steps=args.upsampling_steps,
        threshold=args.threshold,
        cache_dir=args.cache,
        seed=args.seed,
        allow_fallback=args.allow_fallback,
    )
    written = r["replica"]
    if os.path.abspath(written) != os.path.abspath(args.out):
        os.replace(written, args.out)
    for note in r["notes"]:
        print(f"warning: {note}", file=sys.stderr)
    kept = sum(o["in_replica"] for o in r["objects"])
    print(f"wrote {args.out}: {r['method']} replica of {r['scene']}, {kept}/{len(r['objects'])} objects")
    return 0
