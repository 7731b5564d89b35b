"""VGN's loss, L = BCE(q, y) + y·(L_rot + 0.01·MSE(w)), with the paper's all-voxel negatives switch.

``negatives=True`` (the paper's modification): the BCE term runs over every voxel of the grid;
voxels without an annotation are labelled negative. ``negatives=False`` (VGN's sparse supervision):
the BCE term runs over the annotated voxels only. In both, the rotation and width terms are
averaged over the positive voxels (VGN averages them over its samples, about half of which are
positive after its balancing: a constant factor that Adam absorbs).

``pos_weight`` multiplies the BCE of positive voxels. With all-voxel negatives a grid holds ~64 000
negatives against a few dozen positives; the paper does not say it reweights, so 1 (none) is the
default, and the choice is the trainer's to document.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F


def rotate_pi_about_z(q: torch.Tensor) -> torch.Tensor:
    """q ⊗ (0, 0, 1, 0) for xyzw quaternions along dim 1: the same grasp turned by π about its approach."""
    x, y, z, w = q.unbind(1)
    return torch.stack([y, -x, w, -z], dim=1)


def rotation_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Per-voxel 1 - |<q̂, r>| minimised over the gripper's two symmetric rotations (dim 1 = xyzw)."""
    a = (pred * target).sum(1).abs()
    b = (pred * rotate_pi_about_z(target)).sum(1).abs()
    return 1.0 - torch.maximum(a, b)


def vgn_loss(
    quality_logits: torch.Tensor,
    quat: torch.Tensor,
    width: torch.Tensor,
    batch: dict[str, torch.Tensor],
    *,
    negatives: bool = True,
    pos_weight: float = 1.0,
) -> tuple[torch.Tensor, dict[str, float]]:
    """The loss of one batch (network outputs and ``dataset`` maps) and its parts as floats."""
    y = batch["label"]
    mask = batch["mask"]
    weight = torch.where(y > 0, torch.as_tensor(pos_weight, dtype=y.dtype), torch.ones_like(y))
    bce = F.binary_cross_entropy_with_logits(quality_logits, y, weight=weight, reduction="none")
    if negatives:
        q_term = bce.mean()
    else:
        q_term = (bce * mask).sum() / mask.sum().clamp(min=1)
    pos = (y > 0) & mask
    n_pos = pos.sum().clamp(min=1)
    rot = (rotation_loss(quat, batch["quat"]) * pos).sum() / n_pos
    mse = (((width - batch["width"]) ** 2) * pos).sum() / n_pos
    loss = q_term + rot + 0.01 * mse
    return loss, {"quality": q_term.item(), "rotation": rot.item(), "width": mse.item()}
