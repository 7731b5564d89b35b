"""Argument types shared by the verbs: numbers the core can take, refused by argparse otherwise.

Each type turns a command-line word into a value or raises ``argparse.ArgumentTypeError``, so a
bad number is one line naming the flag and the value (exit 2), never an ``OverflowError`` from
the conversion into Rust nor a NaN that reaches a JSON encoder. Ranges with a meaning (how many
scenes, how many cameras) are the core's constants; the core checks them again for API callers.
"""

from __future__ import annotations

import argparse
import math

#: Integers that fit the core's unsigned 64-bit seeds.
SEED_MAX = 2**64 - 1
#: Counts beyond this are no count a run can finish (and would overflow the core's sizes).
COUNT_MAX = 2**31 - 1


def _int(text: str) -> int:
    try:
        return int(text, 0) if text.lower().startswith(("0x", "0o", "0b")) else int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def bounded(lo: int, hi: int):
    """An integer type for values ``lo`` to ``hi``."""

    def parse(text: str) -> int:
        v = _int(text)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{v} is out of range: must be {lo} to {hi}")
        return v

    parse.__name__ = "integer"
    return parse


#: A seed: 0 to 2^64-1.
seed = bounded(0, SEED_MAX)
#: A count of at least 1.
count = bounded(1, COUNT_MAX)
#: A count that may be 0.
natural = bounded(0, COUNT_MAX)


def finite(text: str) -> float:
    """A finite real number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text} is not finite")
    return v


def positive(text: str) -> float:
    """A finite real number above 0."""
    v = finite(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"{v} must be above 0")
    return v


def fraction(text: str) -> float:
    """A real number from 0 to 1."""
    v = finite(text)
    if not 0 <= v <= 1:
        raise argparse.ArgumentTypeError(f"{v} must be from 0 to 1")
    return v


def add_overwrite(parser: argparse.ArgumentParser, what: str = "--out") -> None:
    """The ``--overwrite`` flag of a verb that writes a folder whole."""
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help=f"replace {what} even when it holds files r2s2r did not write (by default only an empty "
        "folder or an earlier output of this verb is replaced)",
    )
