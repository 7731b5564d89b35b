"""Checkpoints and training settings held to bounds before any tensor is allocated.

A checkpoint is untrusted input: its own config sizes the network (``hidden: 200000`` asked for
320 GB), so every field is checked against the bounds below first, and any malformed file (not a
zip, truncated, wrong keys, a config that does not build the network) is one
:class:`CheckpointError` naming the file and the field. The networks' bounds live here, once,
beside the training settings' (the core does not know the networks).
"""

from __future__ import annotations

import math
import os
from typing import Any

import torch

# Per network, per config field: the range of every number it holds (a tuple field's leaves).
# The reference models sit well inside: ConvONet's widths are 32, VGN's 16-64, CGN's up to 1024
# (the paper's). A width of 2048 or a plane of 256 cells is already minutes per step on CPU; the
# upper ends bound one network to a few GB of parameters and activations.
CONFIG_BOUNDS: dict[str, dict[str, tuple[float, float]]] = {
    "convonet": {
        "hidden": (1, 1024),
        "c_dim": (1, 1024),
        "plane_resolution": (4, 256),
        # Filters double per level: 64 · 2^5 = 2048 channels at the bottom at most.
        "unet_depth": (1, 6),
        "unet_filters": (1, 64),
        "decoder_blocks": (1, 16),
        "padding": (0.0, 1.0),
        "input_points": (1, 100_000),
    },
    "vgn": {
        "encoder_channels": (1, 512),
        "decoder_channels": (1, 512),
        "encoder_kernels": (1, 9),
        "decoder_kernels": (1, 9),
        "head_kernel": (1, 9),
        # VGN's grid is 40³; 160³ is 64 times the voxels.
        "resolution": (8, 160),
    },
    "cgn": {
        "input_points": (1, 100_000),
        "npoint": (1, 20_000),
        "radii": (1e-4, 1.0),
        "nsample": (1, 512),
        "sa_mlps": (1, 2048),
        "global_mlp": (1, 2048),
        "fp_mlps": (1, 2048),
        "head_hidden": (1, 2048),
        "width_bins": (1, 100),
        "max_width": (1e-3, 0.3),
        "crop": (0.0, 5.0),
    },
}

# Fields whose numbers are integers (all the others but these are).
FLOAT_FIELDS = {"padding", "radii", "max_width", "crop"}

# Most optimizer steps one training run takes: 14,000 (ConvONet's default) is 81 minutes on one
# core; ten million is beyond any run this project makes and keeps the cosine schedule finite.
MAX_STEPS = 10_000_000

# Adam's learning rate: above 1 every network here diverges within a step (1e30 wrote a NaN
# checkpoint with exit 0); 0 or less does not train.
LR_RANGE = (0.0, 1.0)


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the file, the field and the value."""


class TrainingDiverged(ValueError):
    """The training loss turned NaN or infinite; no checkpoint is written."""


def check_training(steps: Any, lr: Any, **counts: Any) -> None:
    """Refuse training settings out of range (``steps`` ≥ 1, a finite ``lr`` in (0, 1], each of
    ``counts`` a positive integer) before any data is read or generated."""
    if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= MAX_STEPS:
        raise ValueError(f"steps: value {steps!r}: must be an integer in 1-{MAX_STEPS}")
    lo, hi = LR_RANGE
    if isinstance(lr, bool) or not isinstance(lr, (int, float)) or not (lo < lr <= hi):
        raise ValueError(f"lr: value {lr!r}: must be a finite number in ({lo:g}, {hi:g}]")
    for name, v in counts.items():
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name}: value {v!r}: must be a positive integer")


def check_loss(loss: torch.Tensor, step: int) -> None:
    """Stop a training run whose loss is no longer finite (it would save NaN weights)."""
    value = float(loss.detach())
    if not math.isfinite(value):
        raise TrainingDiverged(f"step {step}: loss is {value}: training diverged (try a lower --lr)")


def read_checkpoint(path: str | os.PathLike, network: str, fmt: str | None = None, version: int | None = None):
    """The checkpoint dict of ``path`` (``weights_only``), its ``format``/``version`` checked when
    given, its ``config`` checked against :data:`CONFIG_BOUNDS` [``network``] and returned with it."""
    p = os.fspath(path)
    try:
        ckpt = torch.load(p, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as e:  # torch raises many kinds for a file that is not its zip
        raise CheckpointError(f"{p}: not a readable torch checkpoint ({type(e).__name__})") from e
    if not isinstance(ckpt, dict):
        raise CheckpointError(f"{p}: field (top level): a {type(ckpt).__name__}, expected a dict")
    if fmt is not None and ckpt.get("format") != fmt:
        raise CheckpointError(f"{p}: field format: {_short(ckpt.get('format'))}, expected {fmt!r}")
    if version is not None and ckpt.get("version") != version:
        raise CheckpointError(f"{p}: field version: {_short(ckpt.get('version'))}, expected {version}")
    for key in ("config", "state_dict"):
        if not isinstance(ckpt.get(key), dict):
            raise CheckpointError(f"{p}: field {key}: missing or not a dict")
    check_config(p, network, ckpt["config"])
    return ckpt


def check_config(path: str, network: str, config: dict) -> None:
    """Refuse a config with unknown fields or a number outside its bound."""
    bounds = CONFIG_BOUNDS[network]
    for field, value in config.items():
        if field not in bounds:
            raise CheckpointError(f"{path}: field config.{_short(field)}: not a {network} config field")
        lo, hi = bounds[field]
        for leaf in _leaves(value):
            ok_type = isinstance(leaf, (int, float)) and not isinstance(leaf, bool)
            if field not in FLOAT_FIELDS:
                ok_type = ok_type and isinstance(leaf, int)
            if not ok_type or not (lo <= leaf <= hi):
                kind = "a number" if field in FLOAT_FIELDS else "an integer"
                raise CheckpointError(
                    f"{path}: field config.{field}: value {_short(leaf)}: must be {kind} in {lo:g}-{hi:g}"
                )


def build_network(path: str, make, ckpt: dict):
    """``make(config)`` loaded with the checkpoint's weights, in eval mode; a config that does not
    build the network or weights that do not fit it are a :class:`CheckpointError`."""
    try:
        net = make(ckpt["config"])
    except (TypeError, ValueError, RuntimeError) as e:
        raise CheckpointError(f"{path}: field config: does not build the network ({e})") from e
    try:
        net.load_state_dict(ckpt["state_dict"])
    except (KeyError, TypeError, RuntimeError) as e:
        first = str(e).splitlines()[0][:200]
        raise CheckpointError(f"{path}: field state_dict: does not fit the network ({first})") from e
    return net.eval()


def _leaves(v):
    if isinstance(v, (list, tuple)):
        for x in v:
            yield from _leaves(x)
    else:
        yield v


def _short(v: Any) -> str:
    """``repr`` of a value from a foreign file, cut short (never echo a whole file's content)."""
    r = repr(v)
    return r if len(r) <= 60 else r[:57] + "..."
