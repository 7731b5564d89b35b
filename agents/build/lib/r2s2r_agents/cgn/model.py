"""Contact-GraspNet: a PointNet++ MSG backbone and four per-point heads, in plain torch.

Layer order follows Sundermeyer et al. (ICRA 2021): three multi-scale set-abstraction levels
(the paper's radii), a global set abstraction, three feature-propagation levels back to the
first level's centroids, and heads for contact success, baseline, approach and width bins.
Centroid counts, neighbourhood sizes and widths are config fields so that a small model trains
on one CPU core. Sampling, ball query and grouping are torch ops; no custom kernels.

One departure from the paper, for small-budget training: the last feature-propagation level also
sees its points' centred xyz. Normalisation is the paper's BatchNorm, over every point (and ball
member) of the batch: with LayerNorm, which normalises each point on its own, nothing keeps the
points' features apart, and a network fitted to one scene's few positive contacts collapsed to one
score, approach and width for every point.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn

MAX_WIDTH = 0.08  # the width bins span [0, MAX_WIDTH] (Panda opening)
HAND_DEPTH = 0.1034  # CGN's hand base to TCP along the approach, m


@dataclass(frozen=True)
class CGNConfig:
    """Sizes of the network. The paper's model is 20 000 input points, centroids 2048/512/128,
    nsample 32/64/128 per scale and widths up to 1024; the default here is CPU-sized."""

    input_points: int = 4096
    npoint: tuple[int, int, int] = (1024, 256, 64)
    radii: tuple[tuple[float, ...], ...] = ((0.02, 0.04, 0.08), (0.04, 0.08, 0.16), (0.08, 0.16, 0.32))
    nsample: tuple[tuple[int, ...], ...] = ((16, 32, 64), (16, 32, 64), (16, 32, 64))
    sa_mlps: tuple[tuple[tuple[int, ...], ...], ...] = (
        ((16, 32), (32, 64), (32, 64)),
        ((32, 64), (64, 128), (64, 128)),
        ((64, 128), (64, 128), (64, 128)),
    )
    global_mlp: tuple[int, ...] = (128, 256)
    fp_mlps: tuple[tuple[int, ...], ...] = ((128, 128), (128, 64), (64, 64))
    head_hidden: int = 64
    width_bins: int = 10
    max_width: float = MAX_WIDTH
    # Points farther than this from the world origin in x or y (the table centre) are dropped
    # before subsampling, so that the far table does not eat the point budget; 0 keeps all.
    crop: float = 0.35

    def to_dict(self) -> dict:
        """Plain dict (tuples become lists) for a checkpoint."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> CGNConfig:
        """Inverse of :meth:`to_dict`."""

        def tup(v):
            return tuple(tup(x) for x in v) if isinstance(v, (list, tuple)) else v

        return cls(**{k: tup(v) for k, v in d.items()})

    def bin_centres(self) -> torch.Tensor:
        """Width of each bin's centre, m."""
        step = self.max_width / self.width_bins
        return (torch.arange(self.width_bins, dtype=torch.float32) + 0.5) * step


@torch.no_grad()
def farthest_point_sample(xyz: torch.Tensor, npoint: int) -> torch.Tensor:
    """Indices (B, npoint) of iterative farthest point sampling, starting at index 0 (deterministic)."""
    if npoint >= xyz.shape[1]:  # every point is a centroid: skip the sequential scan
        return torch.arange(xyz.shape[1], device=xyz.device).expand(xyz.shape[0], -1).clone()
    out = []
    for p in xyz.detach().transpose(1, 2).contiguous():  # (3, N): one sequential scan per cloud
        idx = torch.zeros(npoint, dtype=torch.long, device=xyz.device)
        dist = torch.full((p.shape[1],), float("inf"), dtype=p.dtype, device=p.device)
        far = 0
        for i in range(npoint):
            idx[i] = far
            torch.minimum(dist, torch.sub(p, p[:, far : far + 1]).square_().sum(0), out=dist)
            far = int(dist.argmax())
        out.append(idx)
    return torch.stack(out)


def gather(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """``x`` (B, N, C) at ``idx`` (B, ...) -> (B, ..., C)."""
    b = x.shape[0]
    flat = idx.reshape(b, -1)
    out = torch.gather(x, 1, flat.unsqueeze(-1).expand(-1, -1, x.shape[-1]))
    return out.reshape(*idx.shape, x.shape[-1])


@torch.no_grad()
def ball_query(d2: torch.Tensor, radius: float, k: int) -> torch.Tensor:
    """Indices (B, S, k) of up to ``k`` points within ``radius`` of each centre, given squared
    distances ``d2`` (B, S, N), lowest index first; short balls repeat their first member (a
    centre drawn from the points is always its own member)."""
    n = d2.shape[-1]
    ar = torch.arange(n, device=d2.device)
    cand = torch.where(d2 > radius * radius, n, ar)
    idx = torch.topk(cand, min(k, n), dim=-1, largest=False, sorted=True).values
    return torch.where(idx == n, idx[..., :1], idx)


class PointBatchNorm(nn.BatchNorm1d):
    """BatchNorm of the last (channel) axis over all leading axes: PointNet++'s BatchNorm2d over
    batch, centroids and ball members, for channels-last tensors."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(x.reshape(-1, x.shape[-1])).reshape(x.shape)


def mlp(widths: tuple[int, ...], c_in: int) -> nn.Sequential:
    """Shared point-wise MLP (Linear-BatchNorm-ReLU per layer)."""
    layers: list[nn.Module] = []
    for c in widths:
        # BatchNorm as the paper: each channel is normalised across the points, which keeps the
        # points' features apart (LayerNorm, per point, let them collapse to one vector).
        layers += [nn.Linear(c_in, c), PointBatchNorm(c), nn.ReLU()]
        c_in = c
    return nn.Sequential(*layers)


class SetAbstractionMSG(nn.Module):
    """FPS centroids, then per radius: ball query, grouping (relative xyz / radius + features),
    MLP, max over the ball; the scales are concatenated."""

    def __init__(self, npoint: int, radii, nsample, mlps, c_in: int):
        super().__init__()
        self.npoint, self.radii, self.nsample = npoint, tuple(radii), tuple(nsample)
        self.mlps = nn.ModuleList([mlp(m, c_in + 3) for m in mlps])
        self.c_out = sum(m[-1] for m in mlps)

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        fps = farthest_point_sample(xyz, self.npoint)
        centres = gather(xyz, fps)
        d2 = torch.cdist(centres.detach(), xyz.detach()).square()
        outs = []
        for r, k, net in zip(self.radii, self.nsample, self.mlps, strict=True):
            idx = ball_query(d2, r, k)
            # Dividing by the radius keeps every scale's inputs in [-1, 1].
            g = (gather(xyz, idx) - centres.unsqueeze(2)) / r
            if feats is not None:
                g = torch.cat([g, gather(feats, idx)], dim=-1)
            outs.append(net(g).amax(dim=2))
        return centres, torch.cat(outs, dim=-1), fps


class FeaturePropagation(nn.Module):
    """Inverse-distance interpolation from the 3 nearest coarse points, concatenated with the
    skip features of the fine points, then an MLP."""

    def __init__(self, c_in: int, widths: tuple[int, ...]):
        super().__init__()
        self.net = mlp(widths, c_in)
        self.c_out = widths[-1]

    def forward(self, xyz_fine, xyz_coarse, f_fine, f_coarse) -> torch.Tensor:
        if xyz_coarse.shape[1] == 1:
            up = f_coarse.expand(-1, xyz_fine.shape[1], -1)
        else:
            d, idx = torch.cdist(xyz_fine, xyz_coarse).topk(min(3, xyz_coarse.shape[1]), dim=-1, largest=False)
            w = 1.0 / (d + 1e-8)
            w = w / w.sum(-1, keepdim=True)
            up = (gather(f_coarse, idx) * w.unsqueeze(-1)).sum(2)
        return self.net(torch.cat([up, f_fine], dim=-1))


def head(c_in: int, hidden: int, c_out: int) -> nn.Sequential:
    """Point-wise two-layer head."""
    return nn.Sequential(nn.Linear(c_in, hidden), nn.ReLU(), nn.Linear(hidden, c_out))


class ContactGraspNet(nn.Module):
    """``forward(points (B, N, 3), centred)`` -> per-point predictions at the first SA level's M
    centroids: ``idx`` (B, M) into the input, ``points`` (B, M, 3), ``score_logits`` (B, M),
    ``approach`` and ``baseline`` (B, M, 3, unit, orthogonal), ``width_logits`` (B, M, bins)."""

    def __init__(self, cfg: CGNConfig | None = None):
        super().__init__()
        self.cfg = cfg = cfg or CGNConfig()
        sa, c = [], 0
        for i in range(3):
            layer = SetAbstractionMSG(cfg.npoint[i], cfg.radii[i], cfg.nsample[i], cfg.sa_mlps[i], c)
            sa.append(layer)
            c = layer.c_out
        self.sa = nn.ModuleList(sa)
        self.global_sa = mlp(cfg.global_mlp, c + 3)
        c_skip = [self.sa[0].c_out, self.sa[1].c_out, self.sa[2].c_out]
        c_up = cfg.global_mlp[-1]
        fp = []
        for i, widths in enumerate(cfg.fp_mlps):
            # The last level also sees its points' centred xyz, as PointNet++ does at full resolution.
            layer = FeaturePropagation(c_up + c_skip[2 - i] + (3 if i == 2 else 0), widths)
            fp.append(layer)
            c_up = layer.c_out
        self.fp = nn.ModuleList(fp)
        h = cfg.head_hidden
        self.score_head = head(c_up, h, 1)
        self.approach_head = head(c_up, h, 3)
        self.baseline_head = head(c_up, h, 3)
        self.width_head = head(c_up, h, cfg.width_bins)

    def forward(self, points: torch.Tensor) -> dict[str, torch.Tensor]:
        xyz, feats = points, None
        levels = []
        idx0 = None
        for layer in self.sa:
            xyz, feats, fps = layer(xyz, feats)
            idx0 = fps if idx0 is None else idx0
            levels.append((xyz, feats))
        g = self.global_sa(torch.cat([xyz, feats], dim=-1)).amax(dim=1, keepdim=True)
        up_xyz, up = xyz.mean(dim=1, keepdim=True), g
        for i, (layer, (lx, lf)) in enumerate(zip(self.fp, reversed(levels), strict=True)):
            up = layer(lx, up_xyz, torch.cat([lf, lx], dim=-1) if i == 2 else lf, up)
            up_xyz = lx
        a = F.normalize(self.approach_head(up), dim=-1)
        b = self.baseline_head(up)
        # Gram-Schmidt: the baseline is made orthogonal to the approach inside the network.
        b = F.normalize(b - (b * a).sum(-1, keepdim=True) * a, dim=-1)
        return {
            "idx": idx0,
            "points": levels[0][0],
            "score_logits": self.score_head(up).squeeze(-1),
            "approach": a,
            "baseline": b,
            "width_logits": self.width_head(up),
        }
