"""The procedural object set: recipes for the paper's 546 bottles, bowls, cans and mugs."""

from __future__ import annotations

import os

from r2s2r import _r2s2r


def generate(seed: int = 0, out: str | os.PathLike = "objects.json") -> dict:
    """Build every object of the set (checking each mesh) and write the recipes to ``out``.

    Returns counts per category and split, and the mean mass per category (kg).
    """
    return _r2s2r.generate_objects(int(seed), os.fspath(out))


def default_cache_dir() -> str:
    """Where convex decompositions are cached: ``$R2S2R_CACHE/hulls`` or ``~/.cache/r2s2r/hulls``."""
    root = os.environ.get("R2S2R_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "r2s2r")
    return os.path.join(root, "hulls")


def import_mesh(
    path: str | os.PathLike,
    category: str,
    out: str | os.PathLike,
    *,
    scale: float | None = None,
    up: str | None = None,
    id: str | None = None,
    density: float | None = None,
    friction: float | None = None,
    cache_dir: str | os.PathLike | None = "default",
) -> dict:
    """Import a real mesh (OBJ, STL or PLY) as an object of ``category``.

    ``scale`` converts the file's units to metres (0.01 for centimetres); ``up`` is the file's
    up axis ("y" or "z"); left out, they and ``density`` (kg/m³) and ``friction`` take the core's
    defaults (metres, z up, 500, 0.8). The mesh is repaired (welded, slivers and debris removed, small holes
    filled, orientation fixed), recentred on the table frame and convex-decomposed; a mesh that
    cannot be made watertight is refused with the reason. Returns the import report.
    """
    cache = default_cache_dir() if cache_dir == "default" else (os.fspath(cache_dir) if cache_dir else None)
    f = lambda v: None if v is None else float(v)  # noqa: E731
    summary = _r2s2r.import_object(
        os.fspath(path), category, os.fspath(out), f(scale), up, id, f(density), f(friction), cache
    )
    return summary.to_dict()
