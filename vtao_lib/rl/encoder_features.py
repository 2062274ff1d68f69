"""The frozen encoder between the envs and PPO: raw observations in, {h_fs, proprioception} out.

The policy's state (paper, Method C) is the pre-trained encoder's fusion token h_fs = E(V, T, A) and the
proprioception P (joint angles and velocities of both hands). :class:`EncoderFeatures` computes h_fs once
per env step for all envs in one batch under ``torch.inference_mode``, so PPO stores features, never
images, in its rollout buffer and its gradient passes never reach the encoder.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from vtao_lib.experiments import get_variant
from vtao_lib.models.encoder import FrozenEncoder

PROPRIO_DIM = 96  # joint_pos [48] then joint_vel [48], right hand first


def encoder_inputs(variant_name: str) -> tuple[str, ...]:
    """The observation keys the variant's encoder reads (rgb, tactile, joint_pos), in that order."""
    variant = get_variant(variant_name)
    uses = {"rgb": variant.vision, "tactile": variant.tactile_hands, "joint_pos": variant.action_hands}
    return tuple(key for key, used in uses.items() if used)  # hands: a non-empty tuple is used


def encoder_observation(
    encoder: FrozenEncoder, obs: dict[str, np.ndarray], device, passthrough: tuple[str, ...] = ()
) -> dict[str, np.ndarray]:
    """{"fusion": [B, D], "proprio": [B, 96]} float32 of a batch of raw observations (a dict of [B, ...]),
    then the ``passthrough`` keys of ``obs`` unchanged."""
    used = encoder_inputs(encoder.variant)
    inputs = {key: torch.as_tensor(obs[key], device=device) for key in used}
    if "rgb" in inputs:
        inputs["rgb"] = inputs["rgb"].permute(0, 3, 1, 2).float() / 255.0  # [B, S, S, 3] u8 -> [B, 3, S, S]
    fusion = encoder.fusion_features(inputs.get("rgb"), inputs.get("tactile"), inputs.get("joint_pos"))
    proprio = np.concatenate([obs["joint_pos"], obs["joint_vel"]], axis=1)  # [B, 96]
    features = {"fusion": fusion.cpu().numpy().astype(np.float32), "proprio": proprio.astype(np.float32)}
    return features | {key: obs[key] for key in passthrough}


class EncoderFeatures(VecEnvWrapper):
    """Replace each observation dict by {"fusion": h_fs [D], "proprio": [96]} (terminal observations too).

    The wrapped envs must observe what the encoder reads (:func:`encoder_inputs`) plus joint_pos and
    joint_vel. The keys in ``passthrough`` (e.g. an asymmetric critic's ``cap_state``) are copied through
    unchanged after the two. ``encoder_seconds`` / ``step_seconds`` accumulate the time spent in the
    encoder and in whole vector steps (``step_async`` to the end of ``step_wait``, encoder included);
    :attr:`encoder_share` is their ratio.
    """

    def __init__(
        self,
        venv: VecEnv,
        encoder: FrozenEncoder,
        device: str | torch.device = "cpu",
        passthrough: tuple[str, ...] = (),
    ):
        needed = {*encoder_inputs(encoder.variant), "joint_pos", "joint_vel", *passthrough}
        missing = sorted(needed - set(venv.observation_space.spaces))
        if missing:
            raise ValueError(f"the envs lack {missing}, which the encoder of {encoder.variant} needs")
        space = spaces.Dict(
            {
                "fusion": spaces.Box(-np.inf, np.inf, (encoder.embed_dim,), np.float32),
                "proprio": spaces.Box(-np.inf, np.inf, (PROPRIO_DIM,), np.float32),
                **{key: venv.observation_space[key] for key in passthrough},
            }
        )
        super().__init__(venv, observation_space=space)
        self.encoder, self.device, self.passthrough = encoder, torch.device(device), tuple(passthrough)
        self.encoder_seconds = self.step_seconds = 0.0
        self._step_start = 0.0

    @property
    def encoder_share(self) -> float:
        """Share of the vector-step time spent in the encoder (NaN before the first step)."""
        return self.encoder_seconds / self.step_seconds if self.step_seconds else float("nan")

    def reset_timers(self) -> None:
        self.encoder_seconds = self.step_seconds = 0.0

    def _features(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        start = time.perf_counter()
        features = encoder_observation(self.encoder, obs, self.device, self.passthrough)
        self.encoder_seconds += time.perf_counter() - start
        return features

    def reset(self) -> dict[str, np.ndarray]:
        obs = self.venv.reset()
        return encoder_observation(self.encoder, obs, self.device, self.passthrough)  # not timed: not a step

    def step_async(self, actions: np.ndarray) -> None:
        self._step_start = time.perf_counter()
        self.venv.step_async(actions)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        features = self._features(obs)
        ended = [i for i, info in enumerate(infos) if "terminal_observation" in info]
        if ended:  # PPO bootstraps truncated episodes from these: one more batch through the encoder
            raw = {key: np.stack([infos[i]["terminal_observation"][key] for i in ended]) for key in obs}
            terminal = self._features(raw)
            for row, i in enumerate(ended):
                infos[i]["terminal_observation"] = {key: value[row] for key, value in terminal.items()}
        self.step_seconds += time.perf_counter() - self._step_start
        return features, rewards, dones, infos
