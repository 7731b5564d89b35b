"""VGN's fully convolutional network: a 40³ TSDF in, per-voxel grasp quality, orientation and width out.

Layer shapes follow VGN's ``ConvNet`` (``src/vgn/networks.py``): an encoder of three stride-2
Conv3d layers (kernels 5, 3, 3; 40 → 20 → 10 → 5), a decoder of three Conv3d layers each followed
by nearest upsampling (5 → 10 → 20 → 40), ReLU throughout, and three kernel-5 heads at 40³.
Channel widths are arguments so that a small variant trains on two CPU cores; the defaults are
VGN's (≈313 k parameters).

Outputs: ``quality_logits`` (B, R, R, R), logits of grasp success (sigmoid gives VGN's quality);
``quat`` (B, 4, R, R, R), unit quaternions **xyzw** (scalar last, as VGN/scipy) of the grasp
rotation in the grid's (= world) axes; ``width`` (B, R, R, R), the opening in **voxel units**
(VGN's choice: metres / voxel size), unconstrained.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn


@dataclass(frozen=True)
class VGNConfig:
    """Channel widths and kernels of the network; the defaults are VGN's."""

    encoder_channels: tuple[int, int, int] = (16, 32, 64)
    decoder_channels: tuple[int, int, int] = (64, 32, 16)
    encoder_kernels: tuple[int, int, int] = (5, 3, 3)
    decoder_kernels: tuple[int, int, int] = (3, 3, 5)
    head_kernel: int = 5
    resolution: int = 40

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> VGNConfig:
        """The config from ``to_dict`` output (lists from a checkpoint become tuples)."""
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def conv(cin: int, cout: int, k: int, stride: int = 1) -> nn.Conv3d:
    """A 'same'-padded Conv3d (odd kernels), so that stride 2 halves an even resolution."""
    if k % 2 != 1:
        raise ValueError(f"kernel: {k} must be odd")
    return nn.Conv3d(cin, cout, k, stride=stride, padding=k // 2)


class VGN(nn.Module):
    """Volumetric Grasping Network: encoder, decoder, quality/quaternion/width heads."""

    def __init__(self, cfg: VGNConfig = VGNConfig()):
        super().__init__()
        if cfg.resolution % 8:
            raise ValueError(f"resolution: {cfg.resolution} must be divisible by 8 (three stride-2 layers)")
        self.cfg = cfg
        enc, dec = cfg.encoder_channels, cfg.decoder_channels
        self.encoder = nn.ModuleList(
            [conv(cin, cout, k, 2) for cin, cout, k in zip((1, *enc[:2]), enc, cfg.encoder_kernels)]
        )
        self.decoder = nn.ModuleList(
            [conv(cin, cout, k) for cin, cout, k in zip((enc[2], *dec[:2]), dec, cfg.decoder_kernels)]
        )
        # VGN's three heads (quality 1, quaternion 4, width 1) as one 6-channel convolution: the
        # same function and parameter count, one pass over the 40³ volume instead of three.
        self.heads = conv(dec[2], 6, cfg.head_kernel)
        # Channels-last weights and activations: Conv3d backward on CPU is several times faster.
        self.to(memory_format=torch.channels_last_3d)

    def forward(self, grid: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``grid`` (B, 1, R, R, R) → (quality_logits (B,R,R,R), quat xyzw (B,4,R,R,R), width voxels (B,R,R,R))."""
        r = self.cfg.resolution
        if grid.dim() != 5 or grid.shape[1] != 1 or tuple(grid.shape[2:]) != (r, r, r):
            raise ValueError(f"grid: shape {tuple(grid.shape)}, expected (B, 1, {r}, {r}, {r})")
        x = grid.contiguous(memory_format=torch.channels_last_3d)
        for layer in self.encoder:
            x = F.relu(layer(x))
        for layer, size in zip(self.decoder, (r // 4, r // 2, r)):
            x = F.interpolate(F.relu(layer(x)), size=size, mode="nearest")
        # Slicing the (B, R, R, R, 6) view keeps the heads' gradient channels-last as well.
        out = self.heads(x).permute(0, 2, 3, 4, 1)
        quat = F.normalize(out[..., 1:5], dim=-1).permute(0, 4, 1, 2, 3)
        return out[..., 0], quat, out[..., 5]
