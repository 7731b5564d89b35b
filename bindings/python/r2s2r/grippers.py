"""Grippers: import a manufacturer's URDF, draw a gripper, check it against the shipped ones.

A gripper is a folder with one ``*.urdf`` and a ``manifest.json`` (or a URDF file with the
manifest beside it). :func:`import_urdf` makes one from any URDF, an arm-plus-hand file
included, with nothing written by hand: the Rust core finds the hand, copies its collision
meshes and derives the manifest by forward kinematics, writing how each value was found.
"""

from __future__ import annotations

import os
from pathlib import Path

from r2s2r import _r2s2r, shipped
from r2s2r._r2s2r import GRIPPER_PICTURE_SIZE, Gripper, GripperCheck, GripperImport
from r2s2r.sim import load_gripper

__all__ = ["GRIPPER_PICTURE_SIZE", "GripperCheck", "GripperImport", "check", "import_urdf", "shipped_names", "show"]


def shipped_names() -> list[str]:
    """The shipped grippers' names (the folders of ``r2s2r.shipped.grippers()``)."""
    return sorted(p.name for p in shipped.grippers().iterdir() if (p / "manifest.json").is_file())


def import_urdf(
    urdf: str | os.PathLike,
    out: str | os.PathLike,
    root: str | None = None,
    packages: dict[str, str | os.PathLike] | None = None,
    overwrite: bool = False,
    **overrides,
) -> GripperImport:
    """Import ``urdf`` into the gripper folder ``out``. ``root``: the hand's root link when the
    file holds several hands; ``packages``: package name to folder, for ``package://`` URIs that
    are not found above the URDF; ``overwrite``: replace an ``out`` that is not empty nor an
    earlier import. ``overrides``: manifest values to use instead of derived ones
    (``name``, ``tcp_xyz``, ``approach_axis``, ``closing_axis``, ``open_value``, ``closed_value``,
    ``max_width``, ``force``, ``finger_links``)."""
    pk = {k: os.fspath(v) for k, v in (packages or {}).items()}
    return _r2s2r.import_gripper(os.fspath(urdf), os.fspath(out), root, pk, bool(overwrite), **overrides)


def show(gripper: str | os.PathLike | Gripper, out: str | os.PathLike, size: int = GRIPPER_PICTURE_SIZE) -> None:
    """Draw ``gripper`` open and closed, front and side, with its TCP and axes, to the PNG ``out``."""
    _r2s2r.gripper_picture(load_gripper(gripper), os.fspath(out), int(size))


def check(gripper: str | os.PathLike | Gripper, scene: str | os.PathLike | None = None, seed: int = 0) -> GripperCheck:
    """Run the standard can grasps and a labelling run on ``scene`` (default: the shipped
    ``test_0000``) for ``gripper`` and for the shipped gripper nearest to it in opening."""
    scene = Path(scene) if scene is not None else shipped.scenes() / "test_0000.json"
    references = [load_gripper(n) for n in shipped_names()]
    return _r2s2r.check_gripper(load_gripper(gripper), references, os.fspath(scene), int(seed))
