"""What a checkpoint keeps beyond SB3's zip and the normaliser, so that a resumed run is the uninterrupted
one bit for bit: the random generators (numpy's, which PPO's minibatches draw from; torch's, which its
actions draw from; Python's; CUDA's where there is one), every env's episode record (``env_replay``: a
resume replays it), the episode monitor's running returns and lengths, and the reward normaliser's
discounted returns (``VecNormalize`` does not pickle them).

The checkpoint is taken at an iteration boundary (after the PPO update, before the next rollout), where
the zip's last observation is the envs' current one; the resumed learner keeps it (``load_learner(...,
continues=True)``) instead of resetting the envs, which would add a reset observation to the normaliser
and start every env on a new episode.
"""

from __future__ import annotations

import pickle
import random
from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor, VecNormalize

from vtao_lib.atomic import write_atomic


def snapshot_path(model_path: str | Path) -> Path:
    """Where the resume snapshot of the checkpoint zip ``model_path`` is kept: beside it."""
    model_path = Path(model_path)
    return model_path.with_name(f"{model_path.stem}.resume.pkl")


def _wrapper(venv: VecEnv, kind: type) -> VecEnvWrapper | None:
    """The first wrapper of ``kind`` in ``venv``'s chain of vec-env wrappers, or None."""
    while isinstance(venv, VecEnvWrapper):
        if isinstance(venv, kind):
            return venv
        venv = venv.venv
    return None


def capture(model: BaseAlgorithm) -> dict:
    """The snapshot of ``model``'s run as it is now (at an iteration boundary)."""
    venv = model.get_env()
    monitor, normaliser = _wrapper(venv, VecMonitor), _wrapper(venv, VecNormalize)
    return {
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else None,
        "python": random.getstate(),
        "envs": venv.env_method("episode_record"),
        "monitor": None
        if monitor is None
        else (monitor.episode_returns.copy(), monitor.episode_lengths.copy(), monitor.episode_count),
        "reward_returns": None if normaliser is None else normaliser.returns.copy(),
    }


def save_snapshot(model: BaseAlgorithm, model_path: Path) -> Path:
    """The snapshot of ``model``'s run beside the checkpoint zip ``model_path``, atomically."""
    snapshot = capture(model)
    return write_atomic(snapshot_path(model_path), lambda f: pickle.dump(snapshot, f))


def restore(model: BaseAlgorithm, model_path: Path) -> None:
    """Put ``model``'s envs, counters and random generators back as the snapshot beside ``model_path``
    has them; call it last before ``learn``."""
    path = snapshot_path(model_path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no resume snapshot beside {Path(model_path).name}")
    with open(path, "rb") as f:
        snapshot = pickle.load(f)
    venv = model.get_env()
    if len(snapshot["envs"]) != venv.num_envs:
        raise ValueError(f"{path}: {len(snapshot['envs'])} envs recorded, the learner has {venv.num_envs}")
    for index, record in enumerate(snapshot["envs"]):
        venv.env_method("replay", record, indices=[index])
    monitor, normaliser = _wrapper(venv, VecMonitor), _wrapper(venv, VecNormalize)
    if monitor is not None:
        monitor.episode_returns, monitor.episode_lengths, monitor.episode_count = snapshot["monitor"]
    if normaliser is not None:
        normaliser.returns = snapshot["reward_returns"]
    np.random.set_state(snapshot["numpy"])
    torch.set_rng_state(snapshot["torch"])
    if snapshot["cuda"] is not None and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(snapshot["cuda"])
    random.setstate(snapshot["python"])
