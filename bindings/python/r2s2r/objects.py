"""The procedural object set: recipes for the paper's 546 bottles, bowls, cans and mugs."""

from __future__ import annotations

import json
import os

from r2s2r import _r2s2r


def generate(seed: int = 0, out: str | os.PathLike = "objects.json") -> dict:
    """Build every object of the set (checking each mesh) and write the recipes to ``out``.

    Returns counts per category and split, and the mean mass per category (kg).
    """
    return json.loads(_r2s2r.generate_objects(int(seed), os.fspath(out)))
