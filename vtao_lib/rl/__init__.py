"""Reinforcement learning on the bottle-cap task: PPO runs, curriculum, episode statistics."""
