"""PPO's hyper-parameters as stable-baselines3 takes them, from a config section that names them alike."""

from __future__ import annotations

PPO_KEYS = ("n_steps", "batch_size", "n_epochs", "learning_rate", "gamma", "gae_lambda", "clip_range")


def ppo_settings(section) -> dict:
    """``PPO(**ppo_settings(cfg.rl))``: the keys of :data:`PPO_KEYS` from ``cfg.rl`` or
    ``cfg.learnability``."""
    return {key: getattr(section, key) for key in PPO_KEYS}
