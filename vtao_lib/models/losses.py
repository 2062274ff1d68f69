"""The reconstruction distance L of the paper's loss (Method B) and MAE's per-patch pixel targets.

The paper's L is "the Euclidean distance between two vectors". Per sample, the compared elements (masked
patches, masked tokens, valid future steps) form the two vectors; their distance is divided by the
square root of their number, i.e. it is the sample's RMSE, so that terms of very different sizes (9
object values, 48 x 6 action values, 147 x 768 pixels) are on comparable scales and the paper's weights
1, 2, 5, 2 act on them as weights. The loss is the mean over the batch.
"""

from __future__ import annotations

import torch


def euclidean_rmse(pred: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """Batch mean of ||(pred - target) on compared elements|| / sqrt(number compared); scalar.

    ``weight`` (broadcastable to ``pred``, 1 = compared, 0 = ignored) selects the elements; a sample that
    compares nothing contributes 0.
    """
    weight = weight.expand_as(pred).flatten(1)  # [N, E]
    squared = ((pred - target).flatten(1) ** 2 * weight).sum(1)  # [N]
    count = weight.sum(1).clamp_min(1.0)  # [N]
    return (squared / count).clamp_min(1e-12).sqrt().mean()  # the floor keeps sqrt's gradient finite


def normalised_patches(patches: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    """[N, L, P] pixels -> each patch standardised by its own mean and variance (MAE's norm_pix_loss)."""
    mean = patches.mean(dim=-1, keepdim=True)  # [N, L, 1]
    var = patches.var(dim=-1, keepdim=True)  # [N, L, 1]
    return (patches - mean) / (var + eps) ** 0.5  # [N, L, P]
