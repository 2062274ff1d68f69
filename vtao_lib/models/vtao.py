"""The masked Visual-Tactile-Action-Object transformer (paper, Method B, Fig. 3), MAE style.

The encoder sees the tokens ``(k_fs, k_v, k_c, k_a, k_null)`` of one frame: the fusion token, image
patches, one token per used tactile sensor, one token per action joint group and the 9 learned object
mask tokens (one per O component: position 3, rotation vector 3, size 3). Each modality is masked with
its own ratio; masked tokens never reach the encoder. The decoder fills the hidden positions with a
shared mask token and reconstructs, per modality: the per-patch normalised pixels, the tactile values,
the current and ``horizon`` future actions of each action token's joints, and the 9 object values.
A variant without a modality neither feeds nor reconstructs it and has no parameters for it.

Loss (:mod:`vtao_lib.models.losses`): ``w_img L(V) + w_tac L(T) + w_bot L(O) + w_act L(A..A+p)`` with
L the per-sample RMSE. V is compared on masked patches, T and the current A on masked tokens (on all
tokens when a modality has none masked, e.g. ratio 0), the future A on all tokens at the valid steps, O
on all 9 components. Tactile readings are regressed as values (L is a Euclidean distance, not a
cross-entropy). Joint angles (inputs and targets) and O targets are standardised by the dataset's
statistics, stored as buffers so that they travel in checkpoints.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
from torch import Tensor, nn

from vtao_lib.config import PretrainConfig
from vtao_lib.experiments import Variant, get_variant, tactile_indices, token_groups
from vtao_lib.models.losses import euclidean_rmse, normalised_patches
from vtao_lib.models.masking import ModalityMask, mask_modalities
from vtao_lib.models.tokenizers import ActionTokenizer, PatchEmbed, TactileTokenizer, TokenPositions

NUM_SENSORS, NUM_JOINTS, NUM_OBJECT = 40, 48, 9
IMAGENET_MEAN, IMAGENET_STD = (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)
STD_FLOOR = 1e-3  # a statistic's std below this (a joint that never moves) is taken as this
Statistics = Mapping[str, tuple[np.ndarray | Tensor, np.ndarray | Tensor]]


def _transformer(dim: int, depth: int, heads: int, mlp_ratio: float) -> nn.ModuleList:
    """``depth`` pre-norm ViT blocks (attention + GELU MLP, no dropout)."""
    hidden = int(dim * mlp_ratio)
    layer = dict(dim_feedforward=hidden, dropout=0.0, activation="gelu", batch_first=True, norm_first=True)
    return nn.ModuleList(nn.TransformerEncoderLayer(dim, heads, **layer) for _ in range(depth))


def _fusion_query(block: nn.TransformerEncoderLayer, x: Tensor) -> Tensor:
    """A pre-norm block's output at the fusion token only: x [N, L, D] -> [N, 1, D] = block(x)[:, :1].

    The last block of ``fusion_features`` needs no other output, so it attends from one query only.
    """
    h = block.norm1(x)  # [N, L, D]
    y = x[:, :1] + block.dropout1(block.self_attn(h[:, :1], h, h, need_weights=False)[0])  # [N, 1, D]
    z = block.linear2(block.dropout(block.activation(block.linear1(block.norm2(y)))))
    return y + block.dropout2(z)


class VTAOModel(nn.Module):
    """Encoder ``E(V, T, A) -> (h_fs, h_v, h_c, h_a, h_o)`` and decoder ``D -> (V^, T^, [A^..A^+p], O^)``."""

    def __init__(
        self, variant: Variant, pretrain_cfg: PretrainConfig, image_size: int, statistics: Statistics | None
    ):
        super().__init__()
        cfg, masking, loss = pretrain_cfg.model, pretrain_cfg.masking, pretrain_cfg.loss
        self.variant, self.image_size, self.horizon = variant, image_size, variant.horizon
        self.modalities = variant.modalities
        if not self.modalities:
            raise ValueError(f"variant {variant.name} has no pre-trained encoder (it is trained by RL only)")
        self.mask_ratios = {"img": masking.r_v, "tac": masking.r_c, "act": masking.r_a, "obj": masking.r_o}
        self.loss_weights = {"img": loss.w_img, "tac": loss.w_tac, "act": loss.w_act, "obj": loss.w_bot}
        self._register_statistics(statistics)
        dim, dec_dim = cfg.embed_dim, cfg.decoder_dim

        # Tokenizers: k_v, k_c, k_a, k_null and the fusion token k_fs.
        counts = {}
        if "img" in self.modalities:
            self.patch_embed = PatchEmbed(image_size, cfg.patch_size, dim)
            counts["img"] = self.patch_embed.num_patches
            self.register_buffer("pixel_mean", torch.tensor(IMAGENET_MEAN)[:, None, None], persistent=False)
            self.register_buffer("pixel_std", torch.tensor(IMAGENET_STD)[:, None, None], persistent=False)
        if "tac" in self.modalities:
            self.register_buffer("tactile_index", torch.tensor(tactile_indices(variant)), persistent=False)
            self.tactile_tokenizer = TactileTokenizer(len(self.tactile_index), dim)
            counts["tac"] = len(self.tactile_index)
        if "act" in self.modalities:
            groups = token_groups(variant)
            self.action_tokenizer = ActionTokenizer(groups, dim)
            counts["act"] = len(groups)
        if "obj" in self.modalities:
            self.object_tokens = nn.Parameter(torch.randn(1, NUM_OBJECT, dim) * 0.02)  # [1, 9, D] k_null
            counts["obj"] = NUM_OBJECT
        self.token_counts = counts
        grid = self.patch_embed.grid_size if "img" in counts else None
        self.fusion_token = nn.Parameter(torch.randn(1, 1, dim) * 0.02)  # [1, 1, D] k_fs

        self.positions = TokenPositions(dim, counts, grid)
        self.blocks = _transformer(dim, cfg.depth, cfg.num_heads, cfg.mlp_ratio)
        self.norm = nn.LayerNorm(dim)

        self.decoder_embed = nn.Linear(dim, dec_dim)
        self.decoder_mask_token = nn.Parameter(torch.randn(1, 1, dec_dim) * 0.02)  # [1, 1, Dd]
        self.decoder_positions = TokenPositions(dec_dim, counts, grid)
        self.decoder_blocks = _transformer(dec_dim, cfg.decoder_depth, cfg.decoder_heads, cfg.mlp_ratio)
        self.decoder_norm = nn.LayerNorm(dec_dim)
        head_sizes = {"img": cfg.patch_size**2 * 3, "tac": 1, "obj": 1}
        if "act" in counts:
            head_sizes["act"] = (1 + self.horizon) * self.action_tokenizer.per_group.valid.shape[1]
        self.decoder_heads = nn.ModuleDict({m: nn.Linear(dec_dim, head_sizes[m]) for m in counts})
        self._init_linear_layers()

    def _register_statistics(self, statistics: Statistics | None) -> None:
        """Mean/std buffers of joint_pos [48] and object_state [9]; ``None``: 0/1, e.g. before loading."""
        for key, size in (("joint_pos", NUM_JOINTS), ("object_state", NUM_OBJECT)):
            mean, std = (torch.zeros(size), torch.ones(size)) if statistics is None else statistics[key]
            mean, std = torch.as_tensor(mean, dtype=torch.float32), torch.as_tensor(std, dtype=torch.float32)
            if mean.shape != (size,) or std.shape != (size,):
                raise ValueError(f"statistics[{key!r}]: expected mean and std of shape ({size},)")
            self.register_buffer(f"{key}_mean", mean.clone())
            self.register_buffer(f"{key}_std", std.clamp_min(STD_FLOOR))

    def _init_linear_layers(self) -> None:
        """MAE's initialisation: Xavier-uniform linear layers (and patch projection), zero biases."""
        for module in self.modules():
            if isinstance(module, nn.Linear):
                nn.init.xavier_uniform_(module.weight)
                nn.init.zeros_(module.bias)
        if "img" in self.modalities:
            nn.init.xavier_uniform_(self.patch_embed.proj.weight.view(self.patch_embed.proj.out_channels, -1))

    # ----------------------------------------------------------------------------------------- inputs
    def patchify(self, rgb: Tensor) -> Tensor:
        """[N, 3, S, S] -> [N, L, p*p*3] pixels of each patch, row-major (MAE's layout)."""
        p, g = self.patch_embed.patch_size, self.patch_embed.grid_size
        x = rgb.reshape(rgb.shape[0], 3, g, p, g, p)  # [N, 3, g, p, g, p]
        return torch.einsum("nchpwq->nhwpqc", x).reshape(rgb.shape[0], g * g, p * p * 3)  # [N, L, P]

    def unpatchify(self, patches: Tensor) -> Tensor:
        """[N, L, p*p*3] -> [N, 3, S, S], the inverse of :meth:`patchify` (to show reconstructions)."""
        p, g = self.patch_embed.patch_size, self.patch_embed.grid_size
        x = patches.reshape(patches.shape[0], g, g, p, p, 3)  # [N, g, g, p, p, 3]
        return torch.einsum("nhwpqc->nchpwq", x).reshape(patches.shape[0], 3, g * p, g * p)  # [N, 3, S, S]

    def check_inputs(self, batch: Mapping[str, Tensor | None]) -> int:
        """The batch size; ValueError when an input the variant uses is missing or mis-shaped."""
        needed = {"img": ("rgb", (3, self.image_size, self.image_size)), "tac": ("tactile", (NUM_SENSORS,))}
        needed["act"] = ("joint_pos", (NUM_JOINTS,))
        sizes = set()
        for modality, (key, shape) in needed.items():
            if modality not in self.modalities:
                continue
            x = batch.get(key)
            if x is None:
                raise ValueError(f"variant {self.variant.name} needs '{key}' but it is None or missing")
            if x.dim() != 1 + len(shape) or tuple(x.shape[1:]) != shape:
                if key == "rgb" and x.dim() == 4 and x.shape[-1] != self.image_size:
                    raise ValueError(f"rgb is {x.shape[-1]} px, the model was built for {self.image_size} px")
                expected = ", ".join(map(str, shape))
                raise ValueError(f"'{key}': expected shape [B, {expected}], got {list(x.shape)}")
            sizes.add(x.shape[0])
        if len(sizes) > 1:
            raise ValueError(f"inputs disagree on the batch size: {sorted(sizes)}")
        return sizes.pop()

    def embed_tokens(self, batch: Mapping[str, Tensor], n: int) -> dict[str, Tensor]:
        """Each used modality's [N, L_m, D] tokens with position and modality embeddings."""
        tokens = {}
        if "img" in self.modalities:
            tokens["img"] = self.patch_embed((batch["rgb"] - self.pixel_mean) / self.pixel_std)  # [N, L_v, D]
        if "tac" in self.modalities:
            tokens["tac"] = self.tactile_tokenizer(batch["tactile"][:, self.tactile_index])  # [N, L_c, D]
        if "act" in self.modalities:
            joints = (batch["joint_pos"] - self.joint_pos_mean) / self.joint_pos_std  # [N, 48]
            tokens["act"] = self.action_tokenizer(joints)  # [N, L_a, D]
        if "obj" in self.modalities:
            tokens["obj"] = self.object_tokens.expand(n, -1, -1)  # [N, 9, D]
        return {name: x + self.positions(name) for name, x in tokens.items()}

    # ----------------------------------------------------------------------------------------- model
    def forward_encoder(
        self,
        batch: Mapping[str, Tensor],
        mask_ratios: Mapping[str, float] | None,
        generator: torch.Generator | None = None,
    ) -> tuple[Tensor, dict[str, ModalityMask]]:
        """Latent [N, 1 + K, D] = (h_fs, kept tokens by modality) and each modality's masking.

        ``mask_ratios`` maps "img"/"tac"/"act"/"obj" to a ratio (``self.mask_ratios`` in pre-training);
        ``None`` keeps every token in order. ``generator`` (on the model's device) draws the masking noise.
        """
        n = self.check_inputs(batch)
        ratios = None if mask_ratios is None else {m: mask_ratios[m] for m in self.modalities}
        kept, masks = mask_modalities(self.embed_tokens(batch, n), ratios, generator)
        x = torch.cat([self.fusion_token.expand(n, -1, -1), *kept.values()], dim=1)  # [N, 1 + K, D]
        for block in self.blocks:
            x = block(x)
        return self.norm(x), masks  # [N, 1 + K, D]

    def forward_decoder(self, latent: Tensor, masks: Mapping[str, ModalityMask]) -> dict[str, Tensor]:
        """Predictions per modality: img [N, L_v, p*p*3], tac [N, L_c], act [N, L_a, 1+p, W], obj [N, 9]."""
        x = self.decoder_embed(latent)  # [N, 1 + K, Dd]
        n, dec_dim = x.shape[0], x.shape[2]
        sequence, start = [x[:, :1]], 1
        for name, m in masks.items():
            visible = x[:, start : start + m.num_kept]  # [N, K_m, Dd]
            start += m.num_kept
            hidden = self.decoder_mask_token.expand(n, self.token_counts[name] - m.num_kept, -1)
            full = torch.cat([visible, hidden], dim=1)  # [N, L_m, Dd] kept first, then masked
            full = torch.gather(full, 1, m.ids_restore[:, :, None].expand(-1, -1, dec_dim))  # original order
            sequence.append(full + self.decoder_positions(name))
        x = torch.cat(sequence, dim=1)  # [N, 1 + L, Dd]
        for block in self.decoder_blocks:
            x = block(x)
        x = self.decoder_norm(x)
        preds, start = {}, 1
        for name in masks:
            preds[name] = self.decoder_heads[name](x[:, start : start + self.token_counts[name]])
            start += self.token_counts[name]
        for name in ("tac", "obj"):
            if name in preds:
                preds[name] = preds[name].squeeze(-1)  # [N, L_m]
        if "act" in preds:
            preds["act"] = preds["act"].unflatten(-1, (1 + self.horizon, -1))  # [N, L_a, 1 + p, W]
        return preds

    def action_targets(self, batch: Mapping[str, Tensor]) -> Tensor:
        """[N, L_a, 1 + p, W] normalised current and future joint angles of each action token's joints."""
        future = batch["future_actions"]  # [N, P, 48]
        if future.shape[1] < self.horizon:
            raise ValueError(f"future_actions has {future.shape[1]} steps, the model predicts {self.horizon}")
        steps = torch.cat([batch["joint_pos"][:, None], future[:, : self.horizon]], dim=1)  # [N, 1 + p, 48]
        steps = (steps - self.joint_pos_mean) / self.joint_pos_std
        return steps[:, :, self.action_tokenizer.per_group.index].transpose(1, 2)  # [N, L_a, 1 + p, W]

    def forward_loss(
        self,
        batch: Mapping[str, Tensor],
        preds: Mapping[str, Tensor],
        masks: Mapping[str, ModalityMask],
    ) -> tuple[Tensor, dict[str, Tensor]]:
        """Weighted sum of the per-modality RMSE terms (module docstring) and the terms by modality."""

        def compared(mask: Tensor) -> Tensor:  # masked tokens, or all when none is masked
            return mask if bool(mask.any()) else torch.ones_like(mask)

        terms = {}
        if "img" in preds:
            target = normalised_patches(self.patchify(batch["rgb"]))  # [N, L_v, P]
            terms["img"] = euclidean_rmse(preds["img"], target, compared(masks["img"].mask)[:, :, None])
        if "tac" in preds:
            target = batch["tactile"][:, self.tactile_index]  # [N, L_c]
            terms["tac"] = euclidean_rmse(preds["tac"], target, compared(masks["tac"].mask))
        if "act" in preds:
            current = compared(masks["act"].mask)[:, :, None]  # [N, L_a, 1]
            future = batch["future_valid"][:, None, : self.horizon].to(current.dtype)  # [N, 1, p]
            steps = torch.cat([current, future.expand(-1, current.shape[1], -1)], dim=2)  # [N, L_a, 1 + p]
            slots = self.action_tokenizer.per_group.valid[None, :, None, :]  # [1, L_a, 1, W]
            terms["act"] = euclidean_rmse(preds["act"], self.action_targets(batch), steps[..., None] * slots)
        if "obj" in preds:
            target = (batch["object_state"] - self.object_state_mean) / self.object_state_std  # [N, 9]
            terms["obj"] = euclidean_rmse(preds["obj"], target, torch.ones_like(target))
        total = sum(self.loss_weights[name] * term for name, term in terms.items())
        return total, terms

    def forward(
        self, batch: Mapping[str, Tensor], generator: torch.Generator | None = None
    ) -> tuple[Tensor, dict[str, Tensor], dict[str, Tensor], dict[str, ModalityMask]]:
        """One pre-training pass with the configured mask ratios: (loss, terms, preds, masks)."""
        latent, masks = self.forward_encoder(batch, self.mask_ratios, generator)
        preds = self.forward_decoder(latent, masks)
        loss, terms = self.forward_loss(batch, preds, masks)
        return loss, terms, preds, masks

    def fusion_features(self, rgb: Tensor | None, tactile: Tensor | None, joint_pos: Tensor | None) -> Tensor:
        """h_fs [B, D] for RL: the encoder's fusion token without masking.

        Takes the full tactile [B, 40] and joint_pos [B, 48] vectors (the variant selects its sensors and
        joints) and rgb [B, 3, S, S] in [0, 1]; inputs the variant does not use may be None.
        """
        batch = {"rgb": rgb, "tactile": tactile, "joint_pos": joint_pos}
        n = self.check_inputs(batch)
        tokens = self.embed_tokens(batch, n)
        x = torch.cat([self.fusion_token.expand(n, -1, -1), *tokens.values()], dim=1)  # [B, 1 + L, D]
        for block in self.blocks[:-1]:
            x = block(x)
        return self.norm(_fusion_query(self.blocks[-1], x))[:, 0]  # [B, D]


def build_model(
    variant: str | Variant,
    pretrain_cfg: PretrainConfig,
    image_size: int,
    statistics: Statistics | None = None,
    device: str | torch.device = "cpu",
) -> VTAOModel:
    """The VTAO model of a pre-trained variant (name or :class:`Variant`) on ``device``."""
    return VTAOModel(get_variant(variant), pretrain_cfg, image_size, statistics).to(device)


def model_summary(model: VTAOModel) -> dict:
    """Token counts per modality (fusion included) and parameter counts (all, encoder only)."""
    tokens = {"fusion": 1, **model.token_counts}
    encoder = sum(p.numel() for n, p in model.named_parameters() if not n.startswith("decoder_"))
    return {
        "variant": model.variant.name,
        "image_size": model.image_size,
        "tokens": tokens,
        "total_tokens": sum(tokens.values()),
        "parameters": sum(p.numel() for p in model.parameters()),
        "encoder_parameters": encoder,
    }
