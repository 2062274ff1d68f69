"""The curriculum's design around the task: what its envs observe and how a stage's actions reach them.

The ``rl`` section picks it. With ``rl.asymmetric_critic`` the envs also observe ``cap_state`` (the
critic's, ``rl/asymmetric.py``; it passes a method's frozen encoder unchanged); with ``rl.left_hold`` the
stage-2 envs play the wrap's scripted hold on the left hand (``rl/left_hold.py``). Training, evaluation and
the rollout figures build their envs here, so a policy always acts in the env it was trained in.
"""

from __future__ import annotations

import gymnasium as gym

from vtao_lib.config import Config
from vtao_lib.rl.asymmetric import CRITIC_ONLY_KEYS
from vtao_lib.rl.learners import EnvDesign
from vtao_lib.rl.left_hold import LeftHold
from vtao_lib.rl.policies import policy_spec
from vtao_lib.sim.env import BimanualBottleCapEnv


def critic_keys(cfg: Config) -> tuple[str, ...]:
    """The observation keys only the critic reads (none without ``rl.asymmetric_critic``)."""
    return CRITIC_ONLY_KEYS if cfg.rl.asymmetric_critic else ()


def observation_keys(cfg: Config, variant: str) -> tuple[str, ...]:
    """What the envs of ``variant``'s policy observe: the method's keys, then the critic's."""
    return (*policy_spec(variant, cfg)[0], *critic_keys(cfg))


def stage_design(cfg: Config, stage: int) -> EnvDesign | None:
    """The action design of ``stage``'s envs: the left hand's scripted hold in stage 2 with
    ``rl.left_hold`` (residual 0: the policy's left part is ignored), else none."""
    if not (cfg.rl.left_hold and stage == 2):
        return None
    return lambda env: LeftHold(env, cfg.env, residual=0.0)


def policy_env(cfg: Config, variant: str, stage: int, extra_obs_keys=(), **env_kwargs) -> gym.Env:
    """One env of ``stage`` as ``variant``'s policy acts in it (``extra_obs_keys`` too, e.g. a figure's);
    ``env_kwargs`` go to the task (bottles, render_mode, ...)."""
    keys = tuple(dict.fromkeys((*observation_keys(cfg, variant), *extra_obs_keys)))
    env = BimanualBottleCapEnv(stage=stage, obs_keys=keys, config=cfg, **env_kwargs)
    design = stage_design(cfg, stage)
    return design(env) if design is not None else env
