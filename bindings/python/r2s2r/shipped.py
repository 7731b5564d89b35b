"""The data shipped inside the package: the default scene set, the gripper descriptions and the
ConvONet checkpoint, found through ``importlib.resources`` so that an installed wheel works
outside any checkout.

``R2S2R_SCENES`` (a scene directory) and ``R2S2R_GRIPPERS`` (a folder of gripper folders)
override the shipped scenes and grippers.
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path


def root() -> Path:
    """The package's data folder (``r2s2r/data``: the checkout's ``scenes/``)."""
    data = files("r2s2r") / "data"
    path = Path(os.fspath(data)) if isinstance(data, os.PathLike) else None
    if path is None or not path.is_dir():
        raise FileNotFoundError(f"r2s2r/data: the package's shipped data is missing ({data}); reinstall r2s2r")
    return path


def scenes() -> Path:
    """The default scene set: ``$R2S2R_SCENES``, else the shipped five test scenes."""
    env = os.environ.get("R2S2R_SCENES")
    return Path(env) if env else root() / "default"


def grippers() -> Path:
    """The folder of gripper folders: ``$R2S2R_GRIPPERS``, else the shipped Panda, xArm and Robotiq 2F-85."""
    env = os.environ.get("R2S2R_GRIPPERS")
    return Path(env) if env else root() / "grippers"


def convonet_checkpoint() -> Path:
    """The shipped ConvONet checkpoint (``models/convonet.pt``)."""
    return root() / "models" / "convonet.pt"
