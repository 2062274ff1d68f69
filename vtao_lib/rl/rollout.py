"""A deterministic episode of a trained policy, kept as a few ego frames with their tactile readout."""

from __future__ import annotations

import numpy as np
from stable_baselines3 import PPO

from vtao_lib.config import Config
from vtao_lib.pretrain import FrozenEncoder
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
    keep = set(np.linspace(1, env.episode_length, n_frames).round().astype(int).tolist())
    frames = []
    try:
        obs, _ = env.reset(seed=seed)
        for t in range(1, env.episode_length + 1):
            batch = {key: obs[key][None] for key in obs_keys}  # [1, ...]
            if encoder is not None:
                batch = encoder_observation(encoder, batch, device)
            action, _ = model.predict(batch, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action[0])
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
