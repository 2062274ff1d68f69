"""A deterministic episode of a trained policy, kept as a few ego frames with their tactile readout."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO

from vtao_lib.config import Config
from vtao_lib.models.encoder import FrozenEncoder
from vtao_lib.rl.encoder_features import encoder_observation
from vtao_lib.rl.policies import policy_spec
from vtao_lib.sim.env import BimanualBottleCapEnv


def rollout_frames(
    model: PPO,
    cfg: Config,
    variant: str,
    stage: int,
    n_frames: int,
    seed: int,
    encoder: FrozenEncoder | None = None,
    device="cpu",
) -> list[dict]:
    """``n_frames`` evenly spaced steps of one deterministic episode on a seen bottle.

    Each frame: "rgb" [S, S, 3] uint8 rendered at ``env.image_size`` whether or not the policy sees it,
    "tactile" [40] (right hand's 20 sensors, then the left's), "step", "cap_angle", "success" and
    "honest_success" after that step. ``encoder``: the frozen encoder of a pre-trained method.
    """
    obs_keys, needs_encoder, _ = policy_spec(variant, cfg)
    if needs_encoder != (encoder is not None):
        raise ValueError(f"variant {variant}: expected {'an' if needs_encoder else 'no'} encoder")
    keys = tuple(dict.fromkeys((*obs_keys, "tactile")))  # tactile for the readout
    env = BimanualBottleCapEnv(
        stage=stage, bottles="seen", obs_keys=keys, render_mode="rgb_array", config=cfg
    )

    def act(obs: dict[str, np.ndarray]) -> np.ndarray:
        batch = {key: obs[key][None] for key in obs_keys}  # [1, ...]
        if encoder is not None:
            batch = encoder_observation(encoder, batch, device)
        return model.predict(batch, deterministic=True)[0][0]

    return record_frames(env, act, n_frames, seed)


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
