"""MAE-style random masking, applied separately to each modality's tokens (paper, Method B).

Each sample's tokens are ranked by uniform noise (argsort); the first ``K = int(L * (1 - ratio))`` are
kept. This is MAE's rule: K is floored, so a ratio of 0.5 keeps 20 of 40 and 24 of 49 tokens, and every
sample keeps the same number. (As in MAE, ``1 - ratio`` is computed in floating point: ratios such as
0.9 can floor one token lower than exact arithmetic would, 10 * (1 - 0.9) -> 0.)
``ids_restore`` un-shuffles the kept tokens plus appended mask tokens back into the original order.
"""

from __future__ import annotations

from typing import NamedTuple

import torch


class ModalityMask(NamedTuple):
    """Which tokens of one modality the encoder did not see."""

    mask: torch.Tensor  # [N, L] 1 = masked (hidden from the encoder), 0 = kept
    ids_restore: torch.Tensor  # [N, L] position of each original token in (kept, then masked) order
    num_kept: int  # K, the same for every sample


def num_kept(length: int, ratio: float) -> int:
    """MAE's number of kept tokens, ``int(L * (1 - ratio))``."""
    if not 0.0 <= ratio < 1.0:
        raise ValueError(f"mask ratio must be in [0, 1), got {ratio}")
    return int(length * (1 - ratio))


def random_masking(
    x: torch.Tensor, ratio: float, generator: torch.Generator | None = None
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """[N, L, D] tokens -> (kept [N, K, D], mask [N, L] with 1 = masked, ids_restore [N, L])."""
    n, length, dim = x.shape
    keep = num_kept(length, ratio)
    noise = torch.rand(n, length, generator=generator, device=x.device)  # [N, L]
    ids_shuffle = torch.argsort(noise, dim=1)  # [N, L] ascending: small noise is kept
    ids_restore = torch.argsort(ids_shuffle, dim=1)  # [N, L]
    ids_keep = ids_shuffle[:, :keep]  # [N, K]
    x_kept = torch.gather(x, 1, ids_keep[:, :, None].expand(-1, -1, dim))  # [N, K, D]
    mask = torch.ones(n, length, device=x.device)  # [N, L]
    mask[:, :keep] = 0
    mask = torch.gather(mask, 1, ids_restore)  # [N, L] in the original token order
    return x_kept, mask, ids_restore


def no_masking(x: torch.Tensor) -> ModalityMask:
    """The identity masking of [N, L, D] tokens: all kept, in order."""
    n, length, _ = x.shape
    ids = torch.arange(length, device=x.device).expand(n, -1)  # [N, L]
    return ModalityMask(torch.zeros(n, length, device=x.device), ids, length)


def mask_modalities(
    tokens: dict[str, torch.Tensor],
    ratios: dict[str, float] | None,
    generator: torch.Generator | None = None,
) -> tuple[dict[str, torch.Tensor], dict[str, ModalityMask]]:
    """Mask each modality's [N, L_m, D] tokens with its own ratio (``None``: keep everything in order)."""
    kept, masks = {}, {}
    for name, x in tokens.items():
        if ratios is None:
            kept[name], masks[name] = x, no_masking(x)
            continue
        kept[name], mask, ids_restore = random_masking(x, ratios[name], generator)
        masks[name] = ModalityMask(mask, ids_restore, kept[name].shape[1])
    return kept, masks
