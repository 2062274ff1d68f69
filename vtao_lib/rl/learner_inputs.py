"""What a learner's policy observes: the privileged state, or what one of the paper's methods sees.

The study's arms train on the privileged state (joint_pos, joint_vel, object_state), flattened. Item 3 of
the study puts a method of the paper on an arm's design (its actions, training signal and critic): the
envs observe the method's keys (``vtao_lib.rl.policies.policy_spec``), a pre-trained method's frozen
encoder turns them into {fusion, proprio} (``EncoderFeatures``), and the actor has the method's features
extractor. An asymmetric critic's ``cap_state`` and a gait-driven arm's phase pass the encoder unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.vec_env import VecEnv

from vtao_lib.config import Config
from vtao_lib.experiments import get_variant
from vtao_lib.models.encoder import FrozenEncoder
from vtao_lib.rl.asymmetric import CRITIC_ONLY_KEYS, DESIGN_KEYS
from vtao_lib.rl.encoder_features import EncoderFeatures, encoder_observation
from vtao_lib.rl.policies import open_encoder, policy_spec

PRIVILEGED_KEYS = ("joint_pos", "joint_vel", "object_state")


@dataclass(frozen=True)
class LearnerInputs:
    """The privileged state (``variant`` None) or a method's inputs, with its frozen encoder if it has one."""

    variant: str | None = None
    encoder: FrozenEncoder | None = None

    def env_keys(self, cfg: Config) -> tuple[str, ...]:
        """The env observation keys the policy's inputs are made of."""
        return PRIVILEGED_KEYS if self.variant is None else policy_spec(self.variant, cfg)[0]

    def policy_kwargs(self, cfg: Config) -> dict:
        """The method's features extractor for the learner's ``policy_kwargs`` ({} for the privileged
        state); the MLP widths and initial std stay the arm's."""
        if self.variant is None:
            return {}
        kwargs = policy_spec(self.variant, cfg)[2]
        return {key: kwargs[key] for key in ("features_extractor_class", "features_extractor_kwargs")}

    def wrap(self, venv: VecEnv) -> VecEnv:
        """The envs as the learner sees them: through the frozen encoder when the method has one."""
        if self.encoder is None:
            return venv
        return EncoderFeatures(venv, self.encoder, "cpu", _passthrough(venv.observation_space.spaces))

    def features(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The learner's observation of a batch of raw observations (a dict of [B, ...])."""
        if self.encoder is None:
            return obs
        return encoder_observation(self.encoder, obs, "cpu", _passthrough(obs))


def _passthrough(keys) -> tuple[str, ...]:
    """The keys the encoder leaves as they are: the critic's, and the gait phase of a gait-driven arm."""
    return tuple(key for key in (*DESIGN_KEYS, *CRITIC_ONLY_KEYS) if key in keys)


def learner_inputs(variant: str | None, encoder_path, cfg: Config) -> LearnerInputs:
    """The inputs of ``variant`` (None: the privileged state), its encoder opened and checked."""
    if variant is None:
        if encoder_path is not None:
            raise ValueError(f"an encoder ({encoder_path}) needs a --variant, the method it was trained for")
        return LearnerInputs()
    name = get_variant(variant).name
    return LearnerInputs(name, open_encoder(name, encoder_path, cfg, "cpu"))


def normalised_keys(space: spaces.Dict) -> list[str]:
    """The observation keys a ``VecNormalize`` standardises: all but images."""
    return [key for key, sub in space.spaces.items() if not is_image_space(sub)]
