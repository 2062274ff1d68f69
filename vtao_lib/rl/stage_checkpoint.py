"""Checkpoints of one curriculum stage: PPO zips and the ``state.json`` that names the latest one.

A checkpoint is written in atomic steps: the normaliser beside the zip when the learner's env has one
(``rl.normalise``: ``<zip stem>.normaliser.pkl``, :func:`normaliser_path`), the PPO zip under
``checkpoints/``, its resume snapshot (``<zip stem>.resume.pkl``: RNG states, the envs' episodes;
``resume_snapshot``), then ``state.json`` naming it (the commit point: the files it names always exist),
then older ones are removed. A stage is resumed by loading the zip ``state.json`` names (and its
normaliser) and restoring its snapshot; the state also carries the episode window of the training-success
moving average, so the curve continues where it stopped. A stage's final files are copies of its last
checkpoint's (:func:`publish`), so a deleted final is restored from it, the same bytes.
"""

from __future__ import annotations

import json
import math
import pickle
import shutil
from collections.abc import Callable
from pathlib import Path

from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from vtao_lib.atomic import replacing, write_atomic
from vtao_lib.rl.resume_snapshot import save_snapshot, snapshot_path

STATE = "state.json"
CHECKPOINTS = "checkpoints"


def read_state(stage_dir: Path) -> dict | None:
    """The stage's state.json, or None for a stage never checkpointed."""
    path = Path(stage_dir) / STATE
    return json.loads(path.read_text()) if path.exists() else None


def json_ready(value):
    """``value`` with NaN and infinities replaced by None, in nested dicts and lists too."""
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(item) for item in value]
    return None if isinstance(value, float) and not math.isfinite(value) else value


def write_json(path: Path, data: dict) -> Path:
    """``data`` as indented, strict JSON at ``path`` (NaN as null), atomically."""
    text = json.dumps(json_ready(data), indent=2, allow_nan=False) + "\n"
    return write_atomic(path, lambda f: f.write(text), binary=False)


def normaliser_path(model_path: str | Path) -> Path:
    """Where the observation and reward normaliser of the PPO zip ``model_path`` is kept: beside it."""
    model_path = Path(model_path)
    return model_path.with_name(f"{model_path.stem}.normaliser.pkl")


def save_model(model: PPO, path: Path) -> Path:
    """``model`` as an SB3 zip at ``path`` (its env's normaliser first, beside it), atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    normaliser = model.get_vec_normalize_env()
    if normaliser is not None:
        write_atomic(normaliser_path(path), lambda f: pickle.dump(normaliser, f))
    return write_atomic(path, model.save)


def load_normaliser(model_path: str | Path, venv: VecEnv | None = None) -> VecNormalize:
    """The normaliser saved with the PPO zip ``model_path``, around ``venv`` if given (to train on; else
    only its statistics, to act: ``training`` off)."""
    path = normaliser_path(model_path)
    if not path.is_file():
        raise FileNotFoundError(
            f"{path}: no normaliser beside {Path(model_path).name} (rl.normalise trains with one)"
        )
    if venv is not None:
        return VecNormalize.load(str(path), venv)
    with open(path, "rb") as f:
        normaliser = pickle.load(f)
    normaliser.training = False
    return normaliser


def save_checkpoint(model: PPO, stage_dir: Path, state: dict) -> Path:
    """Checkpoint ``model`` after ``state["iterations"]`` iterations; returns the zip's path."""
    name = f"{CHECKPOINTS}/iteration_{state['iterations']:05d}.zip"
    path = save_model(model, stage_dir / name)
    save_snapshot(model, path)
    write_json(stage_dir / STATE, {**state, "checkpoint": name})
    keep = {path, normaliser_path(path), snapshot_path(path)}
    for old in (stage_dir / CHECKPOINTS).glob("iteration_*"):
        if old not in keep:
            old.unlink()
    return path


def publish(checkpoint: Path, final: Path, missing_only: bool = False) -> list[Path]:
    """Copy the checkpoint zip (and its normaliser) onto ``final`` (``missing_only``: those missing), each
    atomically, the normaliser first, so a final zip always has its own. Returns the paths written."""
    pairs = [(normaliser_path(checkpoint), normaliser_path(final)), (checkpoint, final)]
    written = []
    for source, target in pairs:
        if source.exists() and not (missing_only and target.exists()):
            with replacing(target) as tmp:
                shutil.copyfile(source, tmp)
            written.append(target)
    return written


class PeriodicCheckpoint(BaseCallback):
    """Checkpoint every ``every`` iterations, at the start of the next rollout: SB3 ends a rollout before
    the PPO update of its iteration, so only then does the model hold that iteration's update.

    ``state(iterations)`` gives the state.json content; ``saved`` is the iteration already on disk.
    """

    def __init__(
        self, stage_dir: Path, every: int, iteration_steps: int, state: Callable[[int], dict], saved: int = 0
    ):
        super().__init__()
        self.stage_dir, self.every, self.iteration_steps = Path(stage_dir), every, iteration_steps
        self.state, self.saved = state, saved

    def _on_rollout_start(self) -> None:
        done = self.num_timesteps // self.iteration_steps
        if done > self.saved and done % self.every == 0:
            save_checkpoint(self.model, self.stage_dir, self.state(done))
            self.saved = done

    def _on_step(self) -> bool:
        return True
