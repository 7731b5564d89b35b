"""Tabletop scenes: 5-10 upright objects on a table, settled by rapier.

A scene directory holds one ``{id}.json`` per scene and a ``meshes/`` folder of binary PLY
files. Replicas use the same format.
"""

from __future__ import annotations

import os

from r2s2r import _r2s2r
from r2s2r._r2s2r import Scene


def generate(
    split: str = "test",
    count: int = 30,
    seed: int = 0,
    out: str | os.PathLike = "scenes_out",
    *,
    object_seed: int = 0,
    min_objects: int | None = None,
    max_objects: int | None = None,
    overwrite: bool = False,
) -> list[dict]:
    """Sample ``count`` scenes from the objects of ``split`` ("train" or "test") into ``out``.

    The directory appears whole or not at all. An existing ``out`` is replaced only when it is
    empty or an earlier ``generate`` output, unless ``overwrite``. Returns one summary dict per scene.
    """
    summaries = _r2s2r.generate_scenes(
        split, int(count), int(seed), os.fspath(out), int(object_seed), min_objects, max_objects, bool(overwrite)
    )
    return [s.to_dict() for s in summaries]


def rearrange(src: str | os.PathLike, seed: int, out: str | os.PathLike, overwrite: bool = False) -> list[dict]:
    """Keep each scene's objects and sample new poses (the paper's rearranged setting).

    ``out`` may not be or hold ``src``; it replaces only an earlier ``rearrange`` output unless
    ``overwrite``."""
    summaries = _r2s2r.rearrange_scenes(os.fspath(src), int(seed), os.fspath(out), bool(overwrite))
    return [s.to_dict() for s in summaries]


def describe(path: str | os.PathLike) -> dict:
    """Load and validate a scene file; return its summary (objects, categories, poses)."""
    return _r2s2r.describe_scene(os.fspath(path)).to_dict()


def load(path: str | os.PathLike) -> Scene:
    """The :class:`Scene` of a scene file, loaded and validated (meshes included)."""
    return Scene.load(os.fspath(path))
