"""The 3-plane ConvONet: a local-pool PointNet, a shared 2D UNet, a local decoder.

Layer shapes follow ``convolutional_occupancy_networks`` (``LocalPoolPointnet``, ``UNet``,
``LocalDecoder``), including the quirk that points are scattered into plane cells by floor
but features are read back with ``align_corners=True``. Widths and plane resolution are
arguments so that a small model can train on two CPU cores.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn

PLANES = ("xz", "xy", "yz")
AXES = {"xz": (0, 2), "xy": (0, 1), "yz": (1, 2)}


@dataclass(frozen=True)
class ConvONetConfig:
    """Sizes of the network; the reference 3-plane model is hidden 32, c_dim 32, planes 64, UNet depth 4,
    32 filters, 3000 input points."""

    hidden: int = 32
    c_dim: int = 32
    plane_resolution: int = 32
    unet_depth: int = 3
    unet_filters: int = 16
    decoder_blocks: int = 5
    padding: float = 0.1
    input_points: int = 1500

    def to_dict(self) -> dict:
        return asdict(self)


class ResnetBlockFC(nn.Module):
    """Fully connected residual block (two ReLU-linear layers and a shortcut)."""

    def __init__(self, size_in: int, size_out: int | None = None, size_h: int | None = None):
        super().__init__()
        size_out = size_out or size_in
        size_h = size_h or min(size_in, size_out)
        self.fc_0 = nn.Linear(size_in, size_h)
        self.fc_1 = nn.Linear(size_h, size_out)
        nn.init.zeros_(self.fc_1.weight)
        self.shortcut = None if size_in == size_out else nn.Linear(size_in, size_out, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        dx = self.fc_1(F.relu(self.fc_0(F.relu(x))))
        return (x if self.shortcut is None else self.shortcut(x)) + dx


def plane_coordinates(p: torch.Tensor, plane: str, padding: float) -> torch.Tensor:
    """Points in [-0.5, 0.5]³ (with padding) to [0, 1)² on one plane, as ConvONet's ``normalize_coordinate``."""
    xy = p[..., list(AXES[plane])] / (1 + padding + 1e-5) + 0.5
    return xy.clamp(0.0, 1 - 1e-5)


def plane_index(xy: torch.Tensor, reso: int) -> torch.Tensor:
    """Cell index ``floor(x·reso) + reso·floor(y·reso)`` of plane coordinates."""
    ij = (xy * reso).long()
    return ij[..., 0] + reso * ij[..., 1]


class LocalPoolPointnet(nn.Module):
    """PointNet whose blocks concatenate each point's feature with the max over its plane cells."""

    def __init__(self, cfg: ConvONetConfig):
        super().__init__()
        h = cfg.hidden
        self.cfg = cfg
        self.fc_pos = nn.Linear(3, 2 * h)
        self.blocks = nn.ModuleList([ResnetBlockFC(2 * h, h) for _ in range(5)])
        self.fc_c = nn.Linear(h, cfg.c_dim)
        self.unet = UNet(cfg.c_dim, cfg.unet_depth, cfg.unet_filters)

    def pool(self, net: torch.Tensor, cells: dict[str, torch.Tensor]) -> torch.Tensor:
        """Sum over planes of the per-cell max of ``net`` (B, T, C), gathered back per point.

        ``cells`` holds each point's cell in a batch-flattened plane (``b·reso² + index``): rows of a
        2D tensor reduce and gather along dim 0, several times faster on CPU than a strided
        ``scatter_reduce`` along dim 1 of (B, reso², C), and with the same values and gradients.
        """
        b, t, c = net.shape
        flat = net.reshape(b * t, c)
        out = torch.zeros_like(flat)
        for plane in PLANES:
            cell = torch.full((b * self.cfg.plane_resolution**2, c), -1e9, dtype=net.dtype, device=net.device)
            with warnings.catch_warnings():
                # index_reduce is marked beta; its amax is the reduction needed, and the tests pin it.
                warnings.filterwarnings("ignore", message=r"index_reduce\(\) is in beta")
                cell = cell.index_reduce(0, cells[plane], flat, "amax", include_self=False)
            out = out + cell.index_select(0, cells[plane])
        return out.view(b, t, c)

    def forward(self, p: torch.Tensor) -> dict[str, torch.Tensor]:
        cfg = self.cfg
        b, t, _ = p.shape
        reso = cfg.plane_resolution
        offset = (torch.arange(b, device=p.device) * reso * reso)[:, None]
        cells = {pl: (plane_index(plane_coordinates(p, pl, cfg.padding), reso) + offset).reshape(-1) for pl in PLANES}
        net = self.blocks[0](self.fc_pos(p))
        for block in self.blocks[1:]:
            net = block(torch.cat([net, self.pool(net, cells)], dim=2))
        c = self.fc_c(net)
        cd = c.shape[-1]
        flat = c.reshape(b * t, cd)
        ones = torch.ones_like(flat[:, :1])
        planes = {}
        for pl in PLANES:
            sums = torch.zeros((b * reso * reso, cd), dtype=c.dtype, device=c.device).index_add(0, cells[pl], flat)
            counts = torch.zeros((b * reso * reso, 1), dtype=c.dtype, device=c.device).index_add(0, cells[pl], ones)
            mean = (sums / counts.clamp(min=1.0)).view(b, reso * reso, cd)
            # (B, C, H=y, W=x): row index is the plane's second axis, as ConvONet's reshape.
            plane = mean.permute(0, 2, 1).reshape(b, cd, reso, reso)
            planes[pl] = self.unet(plane)
        return planes


class UNet(nn.Module):
    """2D UNet (conv-ReLU pairs, max-pool down, transposed-conv up, concat merges), shared by the planes."""

    def __init__(self, channels: int, depth: int, filters: int):
        super().__init__()
        self.down = nn.ModuleList()
        self.up = nn.ModuleList()
        c_in = channels
        outs = []
        for i in range(depth):
            c_out = filters * 2**i
            self.down.append(_double_conv(c_in, c_out))
            outs.append(c_out)
            c_in = c_out
        for i in range(depth - 1):
            c_out = outs[-2 - i]
            self.up.append(
                nn.ModuleDict(
                    {"up": nn.ConvTranspose2d(c_in, c_out, 2, stride=2), "conv": _double_conv(2 * c_out, c_out)}
                )
            )
            c_in = c_out
        self.final = nn.Conv2d(c_in, channels, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        skips = []
        for i, d in enumerate(self.down):
            x = d(x)
            if i < len(self.down) - 1:
                skips.append(x)
                x = F.max_pool2d(x, 2)
        for u in self.up:
            x = u["up"](x)
            x = u["conv"](torch.cat([x, skips.pop()], dim=1))
        return self.final(x)


def _double_conv(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, padding=1), nn.ReLU(), nn.Conv2d(c_out, c_out, 3, padding=1), nn.ReLU()
    )


class LocalDecoder(nn.Module):
    """Bilinear plane features at each query, summed over planes, into residual FC blocks; one logit."""

    def __init__(self, cfg: ConvONetConfig):
        super().__init__()
        h = cfg.hidden
        self.cfg = cfg
        self.fc_p = nn.Linear(3, h)
        self.fc_c = nn.ModuleList([nn.Linear(cfg.c_dim, h) for _ in range(cfg.decoder_blocks)])
        self.blocks = nn.ModuleList([ResnetBlockFC(h) for _ in range(cfg.decoder_blocks)])
        self.fc_out = nn.Linear(h, 1)

    def forward(self, p: torch.Tensor, planes: dict[str, torch.Tensor]) -> torch.Tensor:
        c = 0
        for pl in PLANES:
            xy = plane_coordinates(p, pl, self.cfg.padding)
            grid = (2.0 * xy - 1.0).unsqueeze(2)  # (B, T, 1, 2)
            f = F.grid_sample(planes[pl], grid, padding_mode="border", align_corners=True, mode="bilinear")
            c = c + f.squeeze(-1).transpose(1, 2)
        net = self.fc_p(p)
        for fc, block in zip(self.fc_c, self.blocks, strict=True):
            net = block(net + fc(c))
        return self.fc_out(F.relu(net)).squeeze(-1)


class ConvONet(nn.Module):
    """Encoder + decoder: ``forward(points, cloud)`` gives occupancy logits of ``points``."""

    def __init__(self, cfg: ConvONetConfig | None = None):
        super().__init__()
        self.cfg = cfg or ConvONetConfig()
        self.encoder = LocalPoolPointnet(self.cfg)
        self.decoder = LocalDecoder(self.cfg)

    def forward(self, points: torch.Tensor, cloud: torch.Tensor) -> torch.Tensor:
        return self.decoder(points, self.encoder(cloud))
