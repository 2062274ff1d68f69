"""What each method's policy sees: SB3 feature extractors and the per-variant spec that picks them.

The paper's state is {h_fs, phi(P)}: the frozen encoder's fusion token and a linear layer phi of the
proprioception P (joint angles and velocities of both hands, 96 values); the object state reaches the
policy only in the Base+Obj baseline. Features per method (D: encoder width, p: ``cfg.rl.proprio_dim``):

* pre-trained variants (V .. VTAO, v1 .. v8): :class:`FusionProprioExtractor`, h_fs [D] + phi(P) [p];
* VTA-Scr: :class:`ScratchExtractor`, a ResNet-style CNN on rgb [64] + an MLP on tactile [64] + an MLP on
  joint_pos [64] + phi(P) [p], all trained by PPO;
* Base: :class:`ProprioExtractor`, phi(P) [p];
* Base+Obj: :class:`ProprioExtractor`, phi(P) [p] + the raw object state [9] (bottle position and
  rotation vector in the camera frame, its size), passed through as h_fs is, unprojected.

The policy and value MLPs (``cfg.rl.net_arch``) follow the features; actor and critic share the extractor.
"""

from __future__ import annotations

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import Tensor, nn

from vtao_lib.config import Config
from vtao_lib.experiments import get_variant, pretrain_source
from vtao_lib.models.encoder import FrozenEncoder, load_encoder
from vtao_lib.rl.encoder_features import PROPRIO_DIM, encoder_inputs

PROPRIO_KEYS = ("joint_pos", "joint_vel")
OBJECT_DIM = 9
SCRATCH_WIDTH = 64  # output width of each VTA-Scr branch (CNN, tactile MLP, joint MLP)
CNN_CHANNELS = (16, 32, 64, 64)  # stem, then one strided residual block per further entry


def proprioception(obs: dict[str, Tensor]) -> Tensor:
    """P [B, 96]: joint_pos [B, 48] then joint_vel [B, 48]."""
    return torch.cat([obs["joint_pos"], obs["joint_vel"]], dim=1)


class FusionProprioExtractor(BaseFeaturesExtractor):
    """{h_fs, phi(P)}: the fusion token [D] passed through, then Linear(96 -> proprio_dim) of P."""

    def __init__(self, observation_space: spaces.Dict, proprio_dim: int):
        super().__init__(observation_space, observation_space["fusion"].shape[0] + proprio_dim)
        self.phi = nn.Linear(PROPRIO_DIM, proprio_dim)

    def forward(self, obs: dict[str, Tensor]) -> Tensor:
        return torch.cat([obs["fusion"], self.phi(obs["proprio"])], dim=1)  # [B, D + p]


class ProprioExtractor(BaseFeaturesExtractor):
    """phi(P) = Linear(96 -> proprio_dim); with an "object_state" observation, the raw state [9] after it."""

    def __init__(self, observation_space: spaces.Dict, proprio_dim: int):
        self.with_object = "object_state" in observation_space.spaces
        super().__init__(observation_space, proprio_dim + (OBJECT_DIM if self.with_object else 0))
        self.phi = nn.Linear(PROPRIO_DIM, proprio_dim)

    def forward(self, obs: dict[str, Tensor]) -> Tensor:
        features = self.phi(proprioception(obs))  # [B, p]
        return torch.cat([features, obs["object_state"]], dim=1) if self.with_object else features


class ResidualBlock(nn.Module):
    """conv3x3 (stride 2) - ReLU - conv3x3, plus a strided 1x1 projection of the input, then ReLU."""

    def __init__(self, c_in: int, c_out: int):
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride=2, padding=1)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, padding=1)
        self.skip = nn.Conv2d(c_in, c_out, 1, stride=2)

    def forward(self, x: Tensor) -> Tensor:
        return torch.relu(self.conv2(torch.relu(self.conv1(x))) + self.skip(x))  # [B, C_out, H/2, W/2]


def mlp(n_in: int, width: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, width), nn.ReLU(), nn.Linear(width, width), nn.ReLU())


class ScratchExtractor(BaseFeaturesExtractor):
    """VTA-Scr: CNN(rgb) [64] + MLP(tactile) [64] + MLP(joint_pos) [64] + phi(P) [proprio_dim].

    The CNN: a strided 5x5 stem, three strided residual blocks and global average pooling (96 px:
    48, 24, 12, 6 px maps). rgb arrives channels-first in [0, 1] (SB3 transposes and scales uint8 images).
    """

    def __init__(self, observation_space: spaces.Dict, proprio_dim: int):
        super().__init__(observation_space, 3 * SCRATCH_WIDTH + proprio_dim)
        if observation_space["rgb"].shape[0] != 3:
            raise ValueError(f"rgb: expected a channels-first space, got {observation_space['rgb'].shape}")
        stem = [nn.Conv2d(3, CNN_CHANNELS[0], 5, stride=2, padding=2), nn.ReLU()]
        blocks = [ResidualBlock(a, b) for a, b in zip(CNN_CHANNELS[:-1], CNN_CHANNELS[1:], strict=True)]
        pool = [nn.AdaptiveAvgPool2d(1), nn.Flatten(), nn.Linear(CNN_CHANNELS[-1], SCRATCH_WIDTH), nn.ReLU()]
        self.cnn = nn.Sequential(*stem, *blocks, *pool)
        self.tactile = mlp(observation_space["tactile"].shape[0], SCRATCH_WIDTH)
        self.joints = mlp(observation_space["joint_pos"].shape[0], SCRATCH_WIDTH)
        self.phi = nn.Linear(PROPRIO_DIM, proprio_dim)

    def forward(self, obs: dict[str, Tensor]) -> Tensor:
        parts = [self.cnn(obs["rgb"]), self.tactile(obs["tactile"]), self.joints(obs["joint_pos"])]
        return torch.cat([*parts, self.phi(proprioception(obs))], dim=1)  # [B, 3 * 64 + p]


def policy_spec(variant_name: str, cfg: Config) -> tuple[tuple[str, ...], bool, dict]:
    """(obs_keys the envs must observe, whether a frozen encoder is needed, PPO ``policy_kwargs``)."""
    variant = get_variant(variant_name)
    if variant.pretrained:
        seen = tuple(key for key in encoder_inputs(variant.name) if key not in PROPRIO_KEYS)
        keys, extractor = (*seen, *PROPRIO_KEYS), FusionProprioExtractor
    elif variant.scratch_vision:
        keys, extractor = ("rgb", "tactile", *PROPRIO_KEYS), ScratchExtractor
    else:
        extra = ("object_state",) if variant.policy_object_state else ()
        keys, extractor = (*PROPRIO_KEYS, *extra), ProprioExtractor
    kwargs = {
        "features_extractor_class": extractor,
        "features_extractor_kwargs": {"proprio_dim": cfg.rl.proprio_dim},
        "net_arch": list(cfg.rl.net_arch),
        "log_std_init": cfg.rl.log_std_init,
    }
    return keys, variant.pretrained, kwargs


# ----- loading -----------------------------------------------------------------------------------------
def open_encoder(variant_name: str, encoder_path, cfg: Config, device) -> FrozenEncoder | None:
    """The frozen encoder the method needs (None for VTA-Scr, Base, Base+Obj); wrong ones are refused."""
    name = get_variant(variant_name).name
    _, needs_encoder, _ = policy_spec(name, cfg)
    if not needs_encoder:
        if encoder_path is not None:
            raise ValueError(f"variant {name} has no pre-trained encoder; got encoder {encoder_path}")
        return None
    if encoder_path is None:
        raise ValueError(f"variant {name} needs the encoder pre-trained as {pretrain_source(name)}")
    try:
        encoder = load_encoder(encoder_path, expected_variant=name, device=device)
    except ValueError as err:
        raise ValueError(
            f"{err} (variant {name} uses the encoder pre-trained as {pretrain_source(name)})"
        ) from err
    if get_variant(name).vision and encoder.image_size != cfg.env.image_size:
        raise ValueError(
            f"{encoder_path} was pre-trained on {encoder.image_size} px images, the envs render "
            f"env.image_size = {cfg.env.image_size} px"
        )
    return encoder
