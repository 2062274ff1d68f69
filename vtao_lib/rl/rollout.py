"""A deterministic episode of a trained policy, kept as a few ego frames with their tactile readout."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np

from vtao_lib.config import Config
from vtao_lib.rl.task_design import policy_env
from vtao_lib.rl.trained_policy import TrainedPolicy


def rollout_frames(policy: TrainedPolicy, cfg: Config, stage: int, n_frames: int, seed: int) -> list[dict]:
    """``n_frames`` evenly spaced steps of one deterministic episode of ``policy`` on a seen bottle, in the
    env of its design (``rl/task_design.policy_env``).

    Each frame: "rgb" [S, S, 3] uint8 rendered at ``env.image_size`` whether or not the policy sees it,
    "tactile" [40] (right hand's 20 sensors, then the left's), "step", "cap_angle", "success" and
    "honest_success" after that step.
    """
    env = policy_env(
        cfg, policy.variant, stage, extra_obs_keys=("tactile",), bottles="seen", render_mode="rgb_array"
    )  # tactile for the readout
    return record_frames(env, policy.act, n_frames, seed)


def record_frames(env: gym.Env, act: Callable[[dict], np.ndarray], n_frames: int, seed: int) -> list[dict]:
    """``n_frames`` evenly spaced steps of one episode of ``act`` (observation -> action) in ``env``, which
    renders rgb arrays and observes "tactile"; each frame as :func:`rollout_frames` describes. Closes env."""
    length = env.unwrapped.episode_length
    keep = set(np.linspace(1, length, n_frames).round().astype(int).tolist())
    frames = []
    try:
        obs, _ = env.reset(seed=seed)
        for t in range(1, length + 1):
            obs, _, terminated, truncated, info = env.step(act(obs))
            if t in keep or terminated or truncated:
                frames.append(
                    {
                        "rgb": env.render(),
                        "tactile": obs["tactile"].copy(),
                        "step": t,
                        "cap_angle": float(info["cap_angle"]),
                        "success": bool(info["success"]),
                        "honest_success": bool(info["honest_success"]),
                    }
                )
            if terminated or truncated:
                break
    finally:
        env.close()
    return frames
