"""A pre-trained VTAO model from its ``encoder.pt``, and the frozen encoder RL reads (h_fs).

``vtao_lib.pretrain`` writes the file (``ENCODER_FORMAT``: variant, pre-training settings, image size,
normalisation statistics, state dict); everything downstream of pre-training loads it from here, so RL and
the benchmarks depend on the model, not on its trainer.
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import Tensor, nn

from vtao_lib.config import LossConfig, MaskingConfig, ModelConfig, PretrainConfig
from vtao_lib.experiments import get_variant, pretrain_source
from vtao_lib.models.vtao import VTAOModel, build_model

ENCODER = "encoder.pt"
ENCODER_FORMAT = "vtao-encoder"


def pretrain_config(data: dict) -> PretrainConfig:
    """A PretrainConfig from its plain-data form (``to_dict``)."""
    parts = {"model": ModelConfig, "masking": MaskingConfig, "loss": LossConfig}
    return PretrainConfig(**{k: parts[k](**v) if k in parts else v for k, v in data.items()})


def resolve_device(name: str) -> torch.device:
    """cfg.device as a torch device: "auto" is cuda when available, else cpu."""
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    return torch.device(name)


def encoder_file(path: str | Path) -> Path:
    path = Path(path)
    return path / ENCODER if path.is_dir() else path


def load_model(path: str | Path, device: str | torch.device = "cpu") -> VTAOModel:
    """The whole pre-trained model (encoder and decoder) of ``encoder.pt`` (or its folder), eval mode."""
    path = encoder_file(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such encoder file")
    try:
        encoder = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several kinds for a file that is not a torch archive
        raise ValueError(f"{path} is not a VTAO encoder file (torch.load failed: {err})") from err
    if not isinstance(encoder, dict) or encoder.get("format") != ENCODER_FORMAT:
        raise ValueError(f"{path} is not a VTAO encoder file (expected {ENCODER_FORMAT!r}, as in {ENCODER})")
    model = build_model(
        encoder["variant"], pretrain_config(encoder["pretrain"]), encoder["image_size"], encoder["statistics"]
    )
    model.load_state_dict(encoder["state_dict"])
    return model.to(device).eval()


class FrozenEncoder(nn.Module):
    """A pre-trained VTAO encoder for RL: eval mode, no gradients, ``fusion_features`` -> h_fs."""

    def __init__(self, model: VTAOModel):
        super().__init__()
        self.model = model.eval().requires_grad_(False)
        self.variant = model.variant.name
        self.image_size = model.image_size
        self.embed_dim = model.fusion_token.shape[-1]
        self.eval()

    def train(self, mode: bool = True) -> FrozenEncoder:
        return super().train(False)  # frozen: stays in eval mode

    def fusion_features(self, rgb: Tensor | None, tactile: Tensor | None, joint_pos: Tensor | None) -> Tensor:
        """h_fs [B, D] of rgb [B, 3, S, S] in [0, 1], tactile [B, 40], joint_pos [B, 48] (unused: None).

        Computed under ``torch.inference_mode``; the result is an ordinary tensor, so a policy trained
        by autograd can take it as input.
        """
        device = self.model.fusion_token.device
        inputs = [None if x is None else x.to(device, torch.float32) for x in (rgb, tactile, joint_pos)]
        with torch.inference_mode():
            features = self.model.fusion_features(*inputs)  # [B, D]
        return features.clone()  # outside inference mode: no longer an inference tensor

    forward = fusion_features


def load_encoder(path: str | Path, expected_variant: str | None = None, device="cpu") -> FrozenEncoder:
    """The frozen encoder of ``encoder.pt`` (or its folder).

    ``expected_variant`` refuses an encoder pre-trained otherwise (v1 accepts VTA's, v3 VT's encoder).
    """
    model = load_model(path, device)
    if expected_variant is not None and pretrain_source(expected_variant) != pretrain_source(
        model.variant.name
    ):
        raise ValueError(
            f"{encoder_file(path)} holds the encoder of variant {model.variant.name}, "
            f"not of {get_variant(expected_variant).name}"
        )
    return FrozenEncoder(model)
