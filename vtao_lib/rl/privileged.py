"""PPO with the privileged state (joint_pos, joint_vel, object_state): does the task learn at all?

This is the learnability check of the simulated task (benchmarks/learnability.py), not one of the paper's
methods: the paper's policies never see the object state (except the Base+Obj baseline).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

from vtao_lib.config import Config, LearnabilityConfig
from vtao_lib.sim.env import BimanualBottleCapEnv

PRIVILEGED_KEYS = ("joint_pos", "joint_vel", "object_state")


def with_substeps_scaled(cfg: Config, factor: int) -> Config:
    """The same config with the physics rate (and so the substeps per control step) multiplied."""
    phys = dataclasses.replace(cfg.env.physics, physics_hz=cfg.env.physics.physics_hz * factor)
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, physics=phys))


def _env_factory(cfg: Config, stage: int, bottles, seed: int):
    def make():
        env = BimanualBottleCapEnv(stage=stage, bottles=bottles, obs_keys=PRIVILEGED_KEYS, config=cfg)
        env.reset(seed=seed)
        return env

    return make


def make_vec_env(cfg: Config, stage: int, n_envs: int, seed: int, bottles="seen") -> VecEnv:
    """n_envs workers (subprocesses when more than one), each seeded differently."""
    fns = [_env_factory(cfg, stage, bottles, seed + k) for k in range(n_envs)]
    venv = SubprocVecEnv(fns, start_method="fork") if n_envs > 1 else DummyVecEnv(fns)
    venv.seed(seed)
    return venv


def make_ppo(venv: VecEnv, lc: LearnabilityConfig, seed: int) -> PPO:
    """PPO with the learnability settings of the config."""
    return PPO(
        "MultiInputPolicy",
        venv,
        n_steps=lc.n_steps,
        batch_size=lc.batch_size,
        n_epochs=lc.n_epochs,
        learning_rate=lc.learning_rate,
        gamma=lc.gamma,
        gae_lambda=lc.gae_lambda,
        clip_range=lc.clip_range,
        policy_kwargs={"net_arch": list(lc.net_arch), "log_std_init": lc.log_std_init},
        seed=seed,
        device="cpu",
        verbose=0,
    )


def policy_action(model: PPO, norm: VecNormalize, obs: dict[str, np.ndarray]) -> np.ndarray:
    """The deterministic action [46] of a policy trained behind ``norm`` for one env's observation."""
    batch = {key: value[None] for key, value in obs.items()}  # [1, ...] per key
    action, _ = model.predict(norm.normalize_obs(batch), deterministic=True)
    return np.asarray(action)[0]


def evaluate(
    model: PPO, norm: VecNormalize, cfg: Config, stage: int, episodes: int, seed: int, bottles="seen"
):
    """Deterministic episodes in one env; returns their summaries (see the env's ``episode_summary``)."""
    env = BimanualBottleCapEnv(stage=stage, bottles=bottles, obs_keys=PRIVILEGED_KEYS, config=cfg)
    summaries = []
    try:
        for k in range(episodes):
            obs, _ = env.reset(seed=seed + k)
            done = False
            while not done:
                obs, _, terminated, truncated, info = env.step(policy_action(model, norm, obs))
                done = terminated or truncated
            summaries.append(info["episode_summary"])
    finally:
        env.close()
    return summaries


def rollout_frames(model: PPO, norm: VecNormalize, cfg: Config, stage: int, n_frames: int, seed: int):
    """One deterministic episode on a seen bottle; ``n_frames`` evenly spaced ego frames and captions."""
    env = BimanualBottleCapEnv(
        stage=stage, obs_keys=PRIVILEGED_KEYS, image_size=96, render_mode="rgb_array", config=cfg
    )
    frames, captions = [], []
    keep = set(np.linspace(0, env.episode_length - 1, n_frames).round().astype(int).tolist())
    try:
        obs, _ = env.reset(seed=seed)
        for t in range(env.episode_length):
            obs, _, terminated, truncated, info = env.step(policy_action(model, norm, obs))
            if t in keep or terminated or truncated:
                frames.append(env.render())
                captions.append(f"t={t + 1} cap {info['cap_angle']:.2f} rad")
            if terminated or truncated:
                break
    finally:
        env.close()
    return frames, captions
