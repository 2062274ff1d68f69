"""A learner on the privileged state (joint_pos, joint_vel, object_state): does the task learn at all?

This is the learnability check of the simulated task (benchmarks/learnability.py), not one of the paper's
methods: the paper's policies never see the object state (except the Base+Obj baseline).
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from vtao_lib.config import Config, LearnabilityConfig
from vtao_lib.rl.ppo_settings import ppo_settings
from vtao_lib.rl.rollout import record_frames
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.study.asymmetric import CRITIC_ONLY_KEYS, AsymmetricActorCriticPolicy, AsymmetricSACPolicy
from vtao_lib.study.gait_parameters import GaitParameters
from vtao_lib.study.residual import GaitResidual, learner_gait

PRIVILEGED_KEYS = ("joint_pos", "joint_vel", "object_state")


def observation_keys(cfg: Config) -> tuple[str, ...]:
    """What the learner's envs observe: the privileged state, the held joint targets when actions move them
    (relative targets: the policy must know where they are), and the critic's ``cap_state`` when the learner
    has an asymmetric critic (``learnability.asymmetric_critic``)."""
    relative = ("joint_targets",) if cfg.env.physics.target_mode == "relative" else ()
    return PRIVILEGED_KEYS + relative + (CRITIC_ONLY_KEYS if cfg.learnability.asymmetric_critic else ())


def learner_env(
    cfg: Config, stage: int, bottles="seen", training_signal: bool = False, extra_obs_keys=(), **kwargs
) -> gym.Env:
    """One env as the learner sees it: its observation keys (and ``extra_obs_keys``, e.g. for a figure), and
    the gait under a residual policy when ``learnability.residual_scale`` > 0 (``study/residual.py``), or
    the gait's settings as the action with ``learnability.gait_parameters`` (``study/gait_parameters.py``)."""
    env = BimanualBottleCapEnv(
        stage=stage,
        bottles=bottles,
        obs_keys=tuple(dict.fromkeys((*observation_keys(cfg), *extra_obs_keys))),
        config=cfg,
        training_signal=training_signal,
        **kwargs,
    )
    lc = cfg.learnability
    if lc.gait_parameters:
        return GaitParameters(env, cfg.env, learner_gait(cfg), lc)
    return GaitResidual(env, cfg.env, learner_gait(cfg), lc.residual_scale) if lc.residual_scale > 0 else env


def _env_factory(cfg: Config, stage: int, bottles, seed: int, training_signal: bool):
    def make():
        env = learner_env(cfg, stage, bottles, training_signal)
        env.reset(seed=seed)
        return env

    return make


def make_vec_env(
    cfg: Config, stage: int, n_envs: int, seed: int, bottles="seen", training_signal: bool = False
) -> VecEnv:
    """n_envs workers (subprocesses when more than one), each seeded differently; ``training_signal``
    turns on the config's honesty-aware training (``env.training_signal``) in every worker."""
    fns = [_env_factory(cfg, stage, bottles, seed + k, training_signal) for k in range(n_envs)]
    venv = SubprocVecEnv(fns, start_method="fork") if n_envs > 1 else DummyVecEnv(fns)
    venv.seed(seed)
    return venv


def make_learner(venv: VecEnv, lc: LearnabilityConfig, seed: int) -> BaseAlgorithm:
    """The config's learner (``lc.algorithm``: PPO or SAC) with its learnability settings."""
    common = {"seed": seed, "device": "cpu", "verbose": 0}
    if lc.algorithm == "sac":
        policy = AsymmetricSACPolicy if lc.asymmetric_critic else "MultiInputPolicy"
        sac = {
            key: getattr(lc, key) for key in ("buffer_size", "learning_starts", "batch_size", "learning_rate")
        }
        return SAC(
            policy, venv, gamma=lc.gamma, policy_kwargs={"net_arch": list(lc.net_arch)}, **sac, **common
        )
    policy = AsymmetricActorCriticPolicy if lc.asymmetric_critic else "MultiInputPolicy"
    kwargs = {"net_arch": list(lc.net_arch), "log_std_init": lc.log_std_init}
    return PPO(
        policy, venv, **ppo_settings(lc), target_kl=lc.target_kl or None, policy_kwargs=kwargs, **common
    )


def load_learner(path: str | Path, lc: LearnabilityConfig, env: VecEnv | None = None) -> BaseAlgorithm:
    """A saved learner of the config's kind; its policy class is the config's, not the one pickled in the
    zip (which names the module it lived in when saved: checkpoints outlive a move of the code)."""
    algo, policy = (SAC, AsymmetricSACPolicy) if lc.algorithm == "sac" else (PPO, AsymmetricActorCriticPolicy)
    custom = {"policy_class": policy} if lc.asymmetric_critic else None
    return algo.load(str(path), env=env, device="cpu", custom_objects=custom)


def policy_action(model: BaseAlgorithm, norm: VecNormalize, obs: dict[str, np.ndarray]) -> np.ndarray:
    """The deterministic action [46] of a policy trained behind ``norm`` for one env's observation."""
    batch = {key: value[None] for key, value in obs.items()}  # [1, ...] per key
    action, _ = model.predict(norm.normalize_obs(batch), deterministic=True)
    return np.asarray(action)[0]


def evaluate(
    model: BaseAlgorithm,
    norm: VecNormalize,
    cfg: Config,
    stage: int,
    episodes: int,
    seed: int,
    bottles="seen",
):
    """Deterministic episodes in one env; returns their summaries (see the env's ``episode_summary``)."""
    return run_episodes(model, norm, cfg, stage, bottles, [(seed + k, None) for k in range(episodes)])


def run_episodes(
    model: BaseAlgorithm,
    norm: VecNormalize,
    cfg: Config,
    stage: int,
    bottles,
    resets: list[tuple[int, dict | None]],
) -> list[dict]:
    """One deterministic episode per (reset seed, reset options) in one env; their summaries."""
    env = learner_env(cfg, stage, bottles)
    summaries = []
    try:
        for seed, options in resets:
            obs, _ = env.reset(seed=seed, options=options)
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(policy_action(model, norm, obs))
                done = terminated or truncated
            summaries.append(info["episode_summary"])
    finally:
        env.close()
    return summaries


EVAL_SEED = 50_000  # reset seed of bottle b, episode k: EVAL_SEED + 100 * b + k (the same for every arm)


def evaluate_protocol(
    model: BaseAlgorithm,
    norm: VecNormalize,
    cfg: Config,
    stage: int,
    bottles: list[int],
    episodes_per_bottle: int,
) -> list[dict]:
    """Deterministic episodes of every bottle at the study's fixed reset seeds; their summaries."""
    resets = [(EVAL_SEED + 100 * b + k, {"bottle": b}) for b in bottles for k in range(episodes_per_bottle)]
    return run_episodes(model, norm, cfg, stage, bottles, resets)


def rollout_frames(
    model: BaseAlgorithm, norm: VecNormalize, cfg: Config, stage: int, n_frames: int, seed: int
) -> list[dict]:
    """One deterministic episode on a seen bottle: ``n_frames`` evenly spaced frames with their tactile
    readout (``vtao_lib.rl.rollout.record_frames``; rendered at 96 px, whatever the learner observes)."""
    env = learner_env(cfg, stage, image_size=96, render_mode="rgb_array", extra_obs_keys=("tactile",))
    policy_keys = tuple(model.observation_space.spaces)

    def act(obs: dict[str, np.ndarray]) -> np.ndarray:
        return policy_action(model, norm, {key: obs[key] for key in policy_keys})

    return record_frames(env, act, n_frames, seed)
