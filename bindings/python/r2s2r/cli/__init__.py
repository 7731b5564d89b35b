"""The ``r2s2r`` command-line tool: one verb per stage of the Real2Sim2Real loop.

Each verb is argument parsing plus one call into the Python API (``r2s2r.scenes``, ...), which
is a thin layer over the Rust core. Every verb has ``--help``; outputs are written atomically.

The verbs that need torch (``train``, ``evaluate``, ``experiment``, ``demo``) come from the
``r2s2r-agents`` distribution through the entry-point group ``r2s2r.cli``: each entry point is a
module with ``add_parser(subparsers)``. Without it installed, those verbs say how to install it.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import entry_points

from r2s2r.cli import bench, grippers, label, objects, observe, reconstruct, scenes, serve

#: Verbs of this package, in the order ``--help`` lists them.
VERBS = {
    "objects": objects,
    "scenes": scenes,
    "observe": observe,
    "label": label,
    "grippers": grippers,
    "reconstruct": reconstruct,
    "serve": serve,
    "bench": bench,
}
#: Verbs provided by ``r2s2r-agents`` (entry-point group ``r2s2r.cli``), with their one-line help.
AGENT_VERBS = {
    "train": "train a network: convonet (reconstruction), cgn or vgn (grasps)",
    "evaluate": "score a trained CGN/VGN (or a label file) in original or rearranged scenes",
    "experiment": "run one of the paper's experiments",
    "demo": "run the whole loop on a shipped default scene",
}
#: How to get the agents' verbs.
INSTALL_AGENTS = "pip install r2s2r-agents (from a checkout: pip install ./agents)"


def _missing(verb: str):
    def run(args) -> int:
        print(f"r2s2r {verb}: needs the r2s2r-agents package (torch networks): {INSTALL_AGENTS}", file=sys.stderr)
        return 2

    return run


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="r2s2r",
        description="Geometric Real2Sim2Real grasping: build scenes, observe them, reconstruct replicas, "
        "label grasps by physics in rapier, and train and evaluate grasp networks.",
    )
    sub = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    for module in VERBS.values():
        module.add_parser(sub)
    plugins = {ep.name: ep for ep in entry_points(group="r2s2r.cli")}
    for verb, help_text in AGENT_VERBS.items():
        if verb in plugins:
            plugins.pop(verb).load().add_parser(sub)
        else:
            p = sub.add_parser(verb, help=f"{help_text} (needs r2s2r-agents)")
            p.set_defaults(run=_missing(verb), missing=True)
    for ep in sorted(plugins.values(), key=lambda e: e.name):
        if ep.name not in VERBS:
            ep.load().add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    # A verb whose package is missing takes any arguments, so that it can say what to install.
    args, extra = parser.parse_known_args(argv)
    if extra and not getattr(args, "missing", False):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    from r2s2r import R2S2RError

    try:
        return int(args.run(args) or 0)
    # OSError: a file the user named cannot be read or written (missing, refused, a folder).
    except (ValueError, OSError, R2S2RError) as e:
        print(f"r2s2r {args.verb}: error: {e}", file=sys.stderr)
        if str(e).startswith("internal error"):
            # A bug: name the input that caused it, so that the report can reproduce it.
            line = " ".join(sys.argv[1:] if argv is None else argv)
            print(f"r2s2r {args.verb}: the input that caused it: r2s2r {line}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"r2s2r {args.verb}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
