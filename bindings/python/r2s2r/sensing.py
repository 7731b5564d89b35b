"""Posed depth cameras with Kinect-like noise, instance masks, and scene pictures."""

from __future__ import annotations

import json
import os

from r2s2r import _r2s2r


def observe(
    scene: str | os.PathLike,
    out: str | os.PathLike,
    *,
    cameras: int = 6,
    noise: str = "none",
    level: float = 1.0,
    seed: int = 0,
    rig: str = "ring",
    radius: float = 0.6,
    height: float = 0.5,
) -> dict:
    """Render depth and instance masks of ``scene`` from a camera rig and write them to ``out`` (.npz).

    ``noise`` is "none", "kinect" (SimKinect: pixel shift, 1/8-pixel disparity quantization,
    dot-pattern holes) or "gamma" (GIGA); ``level`` scales it (0 = none). ``rig`` is "ring",
    "hemisphere" (``cameras`` around the table centre at ``radius`` and ``height`` metres) or "side"
    (VGN/GIGA's single side view). Returns a summary.
    """
    text = _r2s2r.observe(
        os.fspath(scene),
        os.fspath(out),
        int(cameras),
        noise,
        float(level),
        int(seed),
        rig,
        float(radius),
        float(height),
    )
    return json.loads(text)


def load(path: str | os.PathLike) -> dict:
    """Read an observation: ``depth`` float32 (K, H, W) m, ``masks`` uint16 (K, H, W)
    (0 background, 65535 table, i + 1 object i), ``intrinsics`` (K, 3, 3), ``extrinsics`` (K, 4, 4)
    camera-to-world in OpenCV axes."""
    return _r2s2r.load_observation(os.fspath(path))


def show(scene: str | os.PathLike, out: str | os.PathLike, *, width: int = 480, height: int = 360) -> None:
    """Draw ``scene`` from an oblique camera and from above, side by side, into the PNG ``out``."""
    _r2s2r.show_scene(os.fspath(scene), os.fspath(out), int(width), int(height))
