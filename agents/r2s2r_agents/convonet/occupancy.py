"""A trained ConvONet as the occupancy model of ``r2s2r.reconstruct`` (MISE's batched callback)."""

from __future__ import annotations

import os

import numpy as np
import torch

from r2s2r_agents.checkpoint import build_network, read_checkpoint
from r2s2r_agents.convonet.model import ConvONet, ConvONetConfig


def load(path: str | os.PathLike) -> ConvONet:
    """Read a checkpoint written by ``agents.convonet.train``; a malformed one is a
    :class:`~r2s2r_agents.checkpoint.CheckpointError` (its config is bounded before the network is built)."""
    p = os.fspath(path)
    ckpt = read_checkpoint(p, "convonet")
    return build_network(p, lambda c: ConvONet(ConvONetConfig(**c)), ckpt)


class ConvONetOccupancy:
    """``encode(cloud)`` once per object, then ``decode(points)`` -> float32 logits, as MISE asks."""

    def __init__(self, net: ConvONet, threads: int | None = None):
        self.net = net
        self.planes = None
        if threads:
            torch.set_num_threads(threads)

    @torch.no_grad()
    def encode(self, cloud: np.ndarray) -> None:
        n = self.net.cfg.input_points
        if len(cloud) > n:
            # The network was trained on clouds of this size; a fixed generator keeps replicas reproducible.
            cloud = cloud[np.random.default_rng(0).choice(len(cloud), n, replace=False)]
        self.planes = self.net.encoder(torch.from_numpy(np.ascontiguousarray(cloud, dtype=np.float32))[None])

    @torch.no_grad()
    def decode(self, points: np.ndarray) -> np.ndarray:
        p = torch.from_numpy(np.ascontiguousarray(points, dtype=np.float32))[None]
        return self.net.decoder(p, self.planes)[0].numpy().astype(np.float32, copy=False)


def from_checkpoint(checkpoint: str | os.PathLike | None = None, threads: int | None = 1) -> ConvONetOccupancy:
    """The entry point ``r2s2r.occupancy: convonet``: the ConvONet of ``checkpoint`` (default the
    one shipped in ``r2s2r``) on ``threads`` torch threads (default 1: on shared cores more
    threads ran slower)."""
    from r2s2r import shipped

    path = shipped.convonet_checkpoint() if checkpoint is None else os.fspath(checkpoint)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no ConvONet checkpoint (train one with `r2s2r train convonet`)")
    return ConvONetOccupancy(load(path), threads=threads)
