"""The ``r2s2r`` command-line tool: one verb per stage of the Real2Sim2Real loop.

Each verb is a thin layer over the Python API (``r2s2r.scenes``, ...), which is a thin layer
over the Rust core. Every verb has ``--help``; outputs are written atomically.
"""

from __future__ import annotations

import argparse
import sys

from r2s2r.cli import bench, demo, evaluate, experiment, label, objects, observe, reconstruct, scenes, train

VERBS = {
    "objects": objects,
    "scenes": scenes,
    "observe": observe,
    "label": label,
    "reconstruct": reconstruct,
    "train": train,
    "evaluate": evaluate,
    "experiment": experiment,
    "bench": bench,
    "demo": demo,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="r2s2r",
        description="Geometric Real2Sim2Real grasping: build scenes, observe them, reconstruct replicas, "
        "label grasps by physics in rapier, and train and evaluate grasp networks.",
    )
    sub = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    for module in VERBS.values():
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from r2s2r import R2S2RError

    try:
        return int(args.run(args) or 0)
    except (ValueError, FileNotFoundError, R2S2RError) as e:
        print(f"r2s2r {args.verb}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"r2s2r {args.verb}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
