"""Contact-GraspNet's losses: top-k BCE on contact success, ADD-S on gripper control points,
class-balanced width-bin BCE (weights 1 / 10 / 1 as the paper)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from r2s2r_agents.cgn.model import HAND_DEPTH

# Five points of the Panda in the r2s2r grasp frame (TCP origin, z approach, x closing): the hand
# base, the two finger roots and the two fingertips, with the fingers at CGN's fixed 0.0527 m
# half-opening. Mirroring x swaps the fingers.
FINGER_X = 0.0527
FINGER_ROOT_Z = -HAND_DEPTH + 0.059
CONTROL_POINTS = torch.tensor(
    [
        [0.0, 0.0, -HAND_DEPTH],
        [FINGER_X, 0.0, FINGER_ROOT_Z],
        [-FINGER_X, 0.0, FINGER_ROOT_Z],
        [FINGER_X, 0.0, 0.0],
        [-FINGER_X, 0.0, 0.0],
    ]
)
SWAPPED = CONTROL_POINTS[[0, 2, 1, 4, 3]]


@dataclass(frozen=True)
class LossConfig:
    """Loss weights and hard-negative mining size."""

    score_weight: float = 1.0
    adds_weight: float = 10.0
    width_weight: float = 1.0
    # Hardest fraction of the predicted points kept by the BCE: the paper keeps 512 of 2048.
    topk_fraction: float = 0.25


def grasp_frames(contact: torch.Tensor, approach: torch.Tensor, baseline: torch.Tensor, width: torch.Tensor):
    """CGN's contact + approach + baseline + width to the r2s2r grasp frame: rotation (..., 3, 3)
    with columns [b, a x b, a] and TCP = c + w/2 b."""
    rot = torch.stack([baseline, torch.cross(approach, baseline, dim=-1), approach], dim=-1)
    return rot, contact + 0.5 * width.unsqueeze(-1) * baseline


def control_points(rot: torch.Tensor, tcp: torch.Tensor, pts: torch.Tensor = CONTROL_POINTS) -> torch.Tensor:
    """World positions (..., 5, 3) of the gripper control points."""
    return torch.einsum("...ij,kj->...ki", rot, pts.to(rot)) + tcp.unsqueeze(-2)


def width_bin(width: torch.Tensor, bins: int, max_width: float) -> torch.Tensor:
    """Bin index of each width over [0, max_width]."""
    return (width / (max_width / bins)).floor().long().clamp(0, bins - 1)


def cgn_loss(out: dict, target: dict, cfg: LossConfig, bins: int, max_width: float) -> dict:
    """Total and component losses of one batch.

    ``out`` is the model's output; ``target`` holds per-predicted-point ``positive`` (B, M) bool,
    ``approach``, ``baseline`` (B, M, 3), ``width`` (B, M), and ``grasps``: a list of (P_b, 4, 4)
    positive grasp poses in the same centred frame as the points.
    """
    logits = out["score_logits"]
    pos = target["positive"]
    bce = F.binary_cross_entropy_with_logits(logits, pos.float(), reduction="none").flatten()
    k = max(1, min(bce.numel(), int(round(cfg.topk_fraction * bce.numel()))))
    score = bce.topk(k).values.mean()

    # ADD-S over the points labelled positive: the predicted grasp at each (its contact, its
    # predicted a and b, the label's width) against every positive ground-truth grasp, either
    # finger order. The confidence weights are detached and normalised: with the paper's plain
    # product, a fresh network whose scores all sit near 0 gives the pose heads no gradient and
    # the pose error pushes the scores down, which on few positives stalls training.
    adds_terms, weights = [], []
    for i, gt in enumerate(target["grasps"]):
        m = pos[i]
        if not m.any() or len(gt) == 0:
            continue
        rot, tcp = grasp_frames(
            out["points"][i][m], out["approach"][i][m], out["baseline"][i][m], target["width"][i][m]
        )
        pred = control_points(rot, tcp)  # (P, 5, 3)
        g_rot, g_tcp = gt[:, :3, :3], gt[:, :3, 3]
        g = torch.cat([control_points(g_rot, g_tcp), control_points(g_rot, g_tcp, SWAPPED)])
        d = (pred.unsqueeze(1) - g.unsqueeze(0)).norm(dim=-1).mean(-1)  # (P, 2G)
        adds_terms.append(d.min(dim=1).values)
        weights.append(torch.sigmoid(logits[i][m]).detach())
    if adds_terms:
        w = torch.cat(weights)
        adds = (w * torch.cat(adds_terms)).sum() / w.sum().clamp(min=1e-6)
    else:
        adds = logits.sum() * 0.0

    # Width bins: multi-label BCE on positive points, each point weighted by the inverse frequency
    # of its bin in the batch so that rare openings count as much as common ones.
    wl = out["width_logits"][pos]
    if len(wl):
        tb = width_bin(target["width"][pos], bins, max_width)
        counts = torch.bincount(tb, minlength=bins).float()
        w = (len(tb) / (counts.clamp(min=1) * (counts > 0).sum()))[tb]
        per_point = F.binary_cross_entropy_with_logits(wl, F.one_hot(tb, bins).float(), reduction="none").mean(-1)
        width = (w * per_point).mean()
    else:
        width = logits.sum() * 0.0
    total = cfg.score_weight * score + cfg.adds_weight * adds + cfg.width_weight * width
    return {"loss": total, "score": score, "adds": adds, "width": width}
