"""Tokenizers of the VTAO encoder (paper, Method B): image patches, tactile sensors, action joint groups.

* :class:`PatchEmbed`: a Conv2d with kernel = stride = patch size (196 tokens at 224/16).
* :class:`TactileTokenizer`: one token per sensor, each sensor's scalar through its own linear layer
  (M2VTP's design): token_s = t_s * w_s + b_s. Binary sensors make a shared MLP with a sensor embedding
  no richer than this, and the per-sensor layer keeps the paper's one-to-one sensor-token mapping.
* :class:`ActionTokenizer`: one token per joint group (``vtao_lib.experiments.token_groups``), a separate
  MLP: a per-group linear layer over the group's joints, GELU, and a shared linear layer.
* :func:`sincos_pos_embed_2d`: MAE's fixed 2-D sin-cos position embedding of a square patch grid.
"""

from __future__ import annotations

import torch
from torch import nn


class PatchEmbed(nn.Module):
    """[N, 3, S, S] image -> [N, (S/p)^2, D] patch tokens, row-major over the patch grid."""

    def __init__(self, image_size: int, patch_size: int, embed_dim: int):
        super().__init__()
        if image_size % patch_size:
            raise ValueError(f"image size {image_size} px is not a multiple of patch size {patch_size} px")
        self.image_size, self.patch_size = image_size, patch_size
        self.grid_size = image_size // patch_size
        self.num_patches = self.grid_size**2
        self.proj = nn.Conv2d(3, embed_dim, kernel_size=patch_size, stride=patch_size)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.proj(images).flatten(2).transpose(1, 2)  # [N, L, D]


class GroupedLinear(nn.Module):
    """A separate linear layer per group of input values: [N, F] -> [N, G, D].

    Group g reads the values ``x[:, groups[g]]`` (groups may differ in size and overlap). The groups are
    gathered into a zero-padded [N, G, max size] tensor; the padding slots' weights are masked to zero.
    """

    def __init__(self, groups: list[list[int]], out_dim: int):
        super().__init__()
        width = max(len(g) for g in groups)
        index = torch.tensor([g + [0] * (width - len(g)) for g in groups])  # [G, W]
        valid = torch.tensor([[1.0] * len(g) + [0.0] * (width - len(g)) for g in groups])  # [G, W]
        self.register_buffer("index", index, persistent=False)
        self.register_buffer("valid", valid, persistent=False)
        bound = width**-0.5  # nn.Linear's default init range for fan-in = group size
        self.weight = nn.Parameter(torch.empty(len(groups), width, out_dim).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(len(groups), out_dim).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        grouped = x[:, self.index]  # [N, G, W]
        weight = self.weight * self.valid[:, :, None]  # [G, W, D]
        return torch.einsum("ngw,gwd->ngd", grouped, weight) + self.bias  # [N, G, D]


class TactileTokenizer(nn.Module):
    """[N, S] sensor readings -> [N, S, D]: one linear layer per sensor (M2VTP)."""

    def __init__(self, num_sensors: int, embed_dim: int):
        super().__init__()
        self.per_sensor = GroupedLinear([[s] for s in range(num_sensors)], embed_dim)

    def forward(self, tactile: torch.Tensor) -> torch.Tensor:
        return self.per_sensor(tactile)  # [N, S, D]


class ActionTokenizer(nn.Module):
    """[N, J] (normalised) joint angles -> [N, G, D]: one token per joint group, per-group MLP input layer."""

    def __init__(self, groups: list[list[int]], embed_dim: int):
        super().__init__()
        self.per_group = GroupedLinear(groups, embed_dim)
        self.mlp_out = nn.Sequential(nn.GELU(), nn.Linear(embed_dim, embed_dim))

    def forward(self, joints: torch.Tensor) -> torch.Tensor:
        return self.mlp_out(self.per_group(joints))  # [N, G, D]


def sincos_pos_embed_1d(dim: int, positions: torch.Tensor) -> torch.Tensor:
    """[M] positions -> [M, dim]: half sines, half cosines of geometric frequencies (MAE)."""
    omega = 1.0 / 10000 ** (torch.arange(dim // 2, dtype=torch.float64) / (dim / 2))  # [dim/2]
    angles = positions.double()[:, None] * omega[None]  # [M, dim/2]
    return torch.cat([angles.sin(), angles.cos()], dim=1).float()  # [M, dim]


def sincos_pos_embed_2d(dim: int, grid_size: int) -> torch.Tensor:
    """[grid^2, dim] fixed embedding of a row-major patch grid: half for the row, half for the column."""
    if dim % 4:
        raise ValueError(f"a 2-D sin-cos position embedding needs a width divisible by 4, got {dim}")
    rows, cols = torch.meshgrid(torch.arange(grid_size), torch.arange(grid_size), indexing="ij")
    # MAE embeds the width coordinate first, then the height.
    return torch.cat(
        [sincos_pos_embed_1d(dim // 2, cols.flatten()), sincos_pos_embed_1d(dim // 2, rows.flatten())], dim=1
    )  # [L, dim]


class TokenPositions(nn.Module):
    """Where a token sits: fixed 2-D sin-cos for image patches, learned index embeddings for the tactile,
    action and object tokens, plus one learned embedding per modality.

    ``token_counts`` maps each modality ("img", "tac", "act", "obj") to its number of tokens.
    """

    def __init__(self, dim: int, token_counts: dict[str, int], grid_size: int | None = None):
        super().__init__()
        self.names = tuple(token_counts)
        self.index = nn.ParameterDict()
        for name, count in token_counts.items():
            if name == "img":
                self.register_buffer("patch_positions", sincos_pos_embed_2d(dim, grid_size)[None])
            else:
                self.index[name] = nn.Parameter(torch.randn(1, count, dim) * 0.02)  # [1, L_m, dim]
        self.modality = nn.Parameter(torch.randn(1, len(self.names), dim) * 0.02)  # [1, M, dim]

    def forward(self, name: str) -> torch.Tensor:
        """[1, L_m, dim] embedding added to every sample's tokens of modality ``name``."""
        position = self.patch_positions if name == "img" else self.index[name]
        return position + self.modality[:, self.names.index(name)][:, None]  # [1, L_m, dim]
