"""A learner on the privileged state (joint_pos, joint_vel, object_state): does the task learn at all?

This is the learnability check of the simulated task (benchmarks/learnability.py), not one of the paper's
methods: the paper's policies never see the object state (except the Base+Obj baseline). Every function
takes ``inputs`` (``study/learner_inputs.py``) to train and evaluate one of the paper's methods on an arm's
design instead.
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
from vtao_lib.study.learner_inputs import LearnerInputs, normalised_keys
from vtao_lib.study.left_policy import LeftHandPolicy
from vtao_lib.study.residual import GaitResidual, learner_gait

PRIVILEGED = LearnerInputs()


def observation_keys(cfg: Config, inputs: LearnerInputs = PRIVILEGED) -> tuple[str, ...]:
    """What the learner's envs observe: the privileged state (or the method's keys), the held joint targets
    when actions move them (relative targets: the policy must know where they are), and the critic's
    ``cap_state`` when the learner has an asymmetric critic (``learnability.asymmetric_critic``)."""
    relative = ("joint_targets",) if cfg.env.physics.target_mode == "relative" else ()
    if relative and inputs.variant is not None:
        raise ValueError(f"relative targets: the inputs of {inputs.variant} do not hold the joint targets")
    critic = CRITIC_ONLY_KEYS if cfg.learnability.asymmetric_critic else ()
    return inputs.env_keys(cfg) + relative + critic


def learner_env(
    cfg: Config,
    stage: int,
    bottles="seen",
    training_signal: bool = False,
    extra_obs_keys=(),
    inputs: LearnerInputs = PRIVILEGED,
    **kwargs,
) -> gym.Env:
    """One env as the learner sees it: its observation keys (and ``extra_obs_keys``, e.g. for a figure), and
    the gait under a residual policy when ``learnability.residual_scale`` > 0 (``study/residual.py``), or
    the gait's settings as the action with ``learnability.gait_parameters`` (``study/gait_parameters.py``), or
    the left hand's part alone with ``learnability.left_only`` (``study/left_policy.py``)."""
    env = BimanualBottleCapEnv(
        stage=stage,
        bottles=bottles,
        obs_keys=tuple(dict.fromkeys((*observation_keys(cfg, inputs), *extra_obs_keys))),
        config=cfg,
        training_signal=training_signal,
        **kwargs,
    )
    lc = cfg.learnability
    if lc.left_only:
        return LeftHandPolicy(env, cfg.env)
    if lc.gait_parameters:
        return GaitParameters(env, cfg.env, learner_gait(cfg), lc)
    return GaitResidual(env, cfg.env, learner_gait(cfg), lc.residual_scale) if lc.residual_scale > 0 else env


def _env_factory(cfg: Config, stage: int, bottles, seed: int, training_signal: bool, inputs: LearnerInputs):
    def make():
        env = learner_env(cfg, stage, bottles, training_signal, inputs=inputs)
        env.reset(seed=seed)
        return env

    return make


def make_vec_env(
    cfg: Config,
    stage: int,
    n_envs: int,
    seed: int,
    bottles="seen",
    training_signal: bool = False,
    inputs: LearnerInputs = PRIVILEGED,
) -> VecEnv:
    """n_envs workers (subprocesses when more than one), each seeded differently; ``training_signal``
    turns on the config's honesty-aware training (``env.training_signal``) in every worker; the workers'
    observations through the method's encoder when ``inputs`` has one."""
    fns = [_env_factory(cfg, stage, bottles, seed + k, training_signal, inputs) for k in range(n_envs)]
    venv = SubprocVecEnv(fns, start_method="fork") if n_envs > 1 else DummyVecEnv(fns)
    venv.seed(seed)
    return inputs.wrap(venv)


def make_normaliser(venv: VecEnv, gamma: float) -> VecNormalize:
    """Running standardisation of the observations (images excepted) and of the rewards."""
    keys = normalised_keys(venv.observation_space)
    return VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=gamma, norm_obs_keys=keys)


def make_learner(
    venv: VecEnv, lc: LearnabilityConfig, seed: int, extractor: dict | None = None
) -> BaseAlgorithm:
    """The config's learner (``lc.algorithm``: PPO or SAC) with its learnability settings; ``extractor``:
    a method's features extractor (``LearnerInputs.policy_kwargs``), else the state is flattened."""
    common = {"seed": seed, "device": "cpu", "verbose": 0}
    extractor = extractor or {}
    if extractor and not lc.asymmetric_critic:
        raise ValueError("a method's inputs on a study arm need learnability.asymmetric_critic: true")
    if lc.algorithm == "sac":
        policy = AsymmetricSACPolicy if lc.asymmetric_critic else "MultiInputPolicy"
        sac = {
            key: getattr(lc, key) for key in ("buffer_size", "learning_starts", "batch_size", "learning_rate")
        }
        kwargs = {"net_arch": list(lc.net_arch), **extractor}
        return SAC(policy, venv, gamma=lc.gamma, policy_kwargs=kwargs, **sac, **common)
    policy = AsymmetricActorCriticPolicy if lc.asymmetric_critic else "MultiInputPolicy"
    kwargs = {"net_arch": list(lc.net_arch), "log_std_init": lc.log_std_init, **extractor}
    return PPO(
        policy, venv, **ppo_settings(lc), target_kl=lc.target_kl or None, policy_kwargs=kwargs, **common
    )


def load_learner(path: str | Path, lc: LearnabilityConfig, env: VecEnv | None = None) -> BaseAlgorithm:
    """A saved learner of the config's kind; its policy class is the config's, not the one pickled in the
    zip (which names the module it lived in when saved: checkpoints outlive a move of the code)."""
    algo, policy = (SAC, AsymmetricSACPolicy) if lc.algorithm == "sac" else (PPO, AsymmetricActorCriticPolicy)
    custom = {"policy_class": policy} if lc.asymmetric_critic else None
    return algo.load(str(path), env=env, device="cpu", custom_objects=custom)


def policy_action(
    model: BaseAlgorithm,
    norm: VecNormalize,
    obs: dict[str, np.ndarray],
    inputs: LearnerInputs = PRIVILEGED,
) -> np.ndarray:
    """The deterministic action (the env's action shape) of a policy trained behind ``norm`` for one env's
    observation (keys the policy does not take, e.g. a figure's, are left out)."""
    features = inputs.features({key: value[None] for key, value in obs.items()})  # [1, ...] per key
    seen = {key: features[key] for key in model.observation_space.spaces}
    action, _ = model.predict(norm.normalize_obs(seen), deterministic=True)
    return np.asarray(action)[0]


def evaluate(
    model: BaseAlgorithm,
    norm: VecNormalize,
    cfg: Config,
    stage: int,
    episodes: int,
    seed: int,
    bottles="seen",
    inputs: LearnerInputs = PRIVILEGED,
):
    """Deterministic episodes in one env; returns their summaries (see the env's ``episode_summary``)."""
    resets = [(seed + k, None) for k in range(episodes)]
    return run_episodes(model, norm, cfg, stage, bottles, resets, inputs)


def run_episodes(
    model: BaseAlgorithm,
    norm: VecNormalize,
    cfg: Config,
    stage: int,
    bottles,
    resets: list[tuple[int, dict | None]],
    inputs: LearnerInputs = PRIVILEGED,
) -> list[dict]:
    """One deterministic episode per (reset seed, reset options) in one env; their summaries."""
    env = learner_env(cfg, stage, bottles, inputs=inputs)
    summaries = []
    try:
        for seed, options in resets:
            obs, _ = env.reset(seed=seed, options=options)
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(policy_action(model, norm, obs, inputs))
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
    inputs: LearnerInputs = PRIVILEGED,
) -> list[dict]:
    """Deterministic episodes of every bottle at the study's fixed reset seeds; their summaries."""
    resets = [(EVAL_SEED + 100 * b + k, {"bottle": b}) for b in bottles for k in range(episodes_per_bottle)]
    return run_episodes(model, norm, cfg, stage, bottles, resets, inputs)


def rollout_frames(
    model: BaseAlgorithm,
    norm: VecNormalize,
    cfg: Config,
    stage: int,
    n_frames: int,
    seed: int,
    inputs: LearnerInputs = PRIVILEGED,
) -> list[dict]:
    """One deterministic episode on a seen bottle: ``n_frames`` evenly spaced frames with their tactile
    readout (``vtao_lib.rl.rollout.record_frames``; rendered at 96 px, whatever the learner observes)."""
    env = learner_env(
        cfg, stage, image_size=96, render_mode="rgb_array", extra_obs_keys=("tactile",), inputs=inputs
    )
    return record_frames(env, lambda obs: policy_action(model, norm, obs, inputs), n_frames, seed)
