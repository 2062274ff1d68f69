"""Demonstration-initialised PPO (DAPG's first step: behaviour cloning, then RL): episodes of the scripted
twist gait (``sim/scripted.py``) recorded in the training envs, and a PPO policy cloned from them.

The gait turns the cap honestly on most bottles but is open-loop; the cloned policy is a closed-loop
approximation of it that PPO then improves. Only the gait's honest successes are kept (filtered
behaviour cloning), so the policy never imitates a slip or a failed stroke. The actor's mean is fitted to
the gait's actions (mean squared error) and the value head to the discounted returns of the recorded,
normalised rewards, so that PPO's first updates start from a critic that knows the demonstrations.
This is a documented deviation of the study (README "Learnability study"): the paper trains from scratch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from vtao_lib.config import Config
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.scripted import backend_gait


@dataclass
class Demonstrations:
    """Control steps of the kept gait episodes, in order."""

    observations: dict[str, np.ndarray]  # key -> [N, ...] raw observations
    actions: np.ndarray  # [N, 46] the gait's actions
    rewards: np.ndarray  # [N] the training env's rewards
    dones: np.ndarray  # [N] True at the last step of an episode
    episodes: int  # episodes recorded
    kept: int  # of them, honest successes


def record_gait(
    cfg: Config, stage: int, obs_keys: tuple[str, ...], episodes: int, seed: int, honest_only: bool = True
) -> Demonstrations:
    """``episodes`` gait episodes in a training env (random seen bottles, the env's reset noise)."""
    env = BimanualBottleCapEnv(stage=stage, obs_keys=obs_keys, config=cfg, training_signal=True)
    actions = backend_gait(cfg.env, env.episode_length)  # [T, 46]
    kept: list[tuple[list, list, list]] = []
    try:
        for k in range(episodes):
            obs, _ = env.reset(seed=seed + k)
            steps = []
            for action in actions:
                next_obs, reward, terminated, truncated, info = env.step(action)
                steps.append((obs, action, reward))
                obs = next_obs
                if terminated or truncated:
                    break
            if info["honest_success"] or not honest_only:
                kept.append(steps)
    finally:
        env.close()
    flat = [step for episode in kept for step in episode]
    if not flat:
        raise RuntimeError(f"none of {episodes} gait episodes was an honest success: nothing to clone")
    dones = np.concatenate([np.arange(len(e)) == len(e) - 1 for e in kept])
    return Demonstrations(
        observations={key: np.stack([s[0][key] for s in flat]) for key in obs_keys},
        actions=np.stack([s[1] for s in flat]).astype(np.float32),
        rewards=np.array([s[2] for s in flat], dtype=np.float64),
        dones=dones,
        episodes=episodes,
        kept=len(kept),
    )


def normalised_returns(demos: Demonstrations, norm: VecNormalize, gamma: float) -> np.ndarray:
    """[N] discounted returns of the rewards as ``norm`` scales them, after it has seen them."""
    running = 0.0
    for reward, done in zip(demos.rewards, demos.dones, strict=True):  # VecNormalize's return statistic
        running = running * gamma + reward
        norm.ret_rms.update(np.array([running]))
        running = 0.0 if done else running
    scaled = np.array([norm.normalize_reward(np.array([r]))[0] for r in demos.rewards])  # [N]
    returns, future = np.zeros_like(scaled), 0.0
    for i in range(len(scaled) - 1, -1, -1):
        future = scaled[i] + (0.0 if demos.dones[i] else gamma * future)
        returns[i] = future
    return returns


def clone_into_ppo(
    model: PPO, norm: VecNormalize, demos: Demonstrations, epochs: int, batch_size: int, seed: int
) -> dict[str, float]:
    """Fit ``model``'s actor mean to the demonstrations' actions and its value head to their returns, after
    updating ``norm``'s observation statistics with them; the final epoch's mean losses."""
    for key, values in demos.observations.items():
        norm.obs_rms[key].update(values.astype(np.float64))
    returns = normalised_returns(demos, norm, model.gamma)
    obs = {k: torch.as_tensor(v) for k, v in norm.normalize_obs(demos.observations).items()}  # [N, ...]
    actions = torch.as_tensor(demos.actions)  # [N, 46]
    targets = torch.as_tensor(returns, dtype=torch.float32)  # [N]
    policy = model.policy
    policy.set_training_mode(True)
    generator = torch.Generator().manual_seed(seed)
    n = len(actions)
    for _ in range(epochs):
        totals = {"action_mse": 0.0, "value_mse": 0.0}
        for index in torch.randperm(n, generator=generator).split(batch_size):
            batch = {k: v[index].float() for k, v in obs.items()}
            mean = policy.get_distribution(batch).distribution.mean  # [B, 46]
            action_loss = torch.mean((mean - actions[index]) ** 2)
            value_loss = torch.mean((policy.predict_values(batch).flatten() - targets[index]) ** 2)
            policy.optimizer.zero_grad()
            (action_loss + value_loss).backward()
            policy.optimizer.step()
            totals["action_mse"] += float(action_loss.detach()) * len(index) / n
            totals["value_mse"] += float(value_loss.detach()) * len(index) / n
    policy.set_training_mode(False)
    return totals
