"""One CSV row (and TensorBoard scalars) per PPO iteration of a curriculum stage.

Training success is the paper's: the moving average over the last ``window`` finished episodes across
all parallel envs (Experiments A); honest success (the env's ``honest_success``: gate v2, judged at every
substep, ``sim/honesty.py``) and the episode figures use the same window. Reward terms are means over
the iteration's env steps, ``steps_per_s`` is the rollout's env steps
per wall second (collection with the encoder, not the PPO update).

Columns: stage, iteration, timesteps, episodes, success, honest_success, cap_angle, explained_fraction,
max_penetration (m), max_contact_force (N), peak_cap_speed, gate v1's honest success, stick_fraction and
gate v2's peaks (``episode_stats.MEANS``), bottle_fell (window means), reward (mean step
reward as the env paid it, before a normaliser's scaling), steps_per_s, then ``reward_<term>`` for each of
the stage's reward terms.
"""

from __future__ import annotations

import csv
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from vtao_lib.atomic import write_atomic
from vtao_lib.rl.episode_stats import window_means

TERM_PREFIX = "reward_"  # column of the mean of one reward term, e.g. reward_right_angle


def _scalar(value):
    if isinstance(value, np.generic):
        return value.item()
    return float("nan") if value is None else value


def plain(summary: dict) -> dict:
    """An episode summary with Python scalars: numpy ones converted, None (a NaN read from JSON) as NaN."""
    return {key: _scalar(value) for key, value in summary.items()}


class IterationLog(BaseCallback):
    """Append a row to ``csv_path`` at the end of every rollout; ``window`` and ``episodes`` carry the
    moving-average state of an earlier run of the stage (resume)."""

    def __init__(
        self,
        csv_path: Path,
        stage: int,
        iteration_steps: int,
        window_size: int,
        window: list[dict] = (),
        episodes: int = 0,
        log: Callable[[str], None] = print,
    ):
        super().__init__()
        self.csv_path, self.stage, self.iteration_steps = Path(csv_path), stage, iteration_steps
        self.window: deque[dict] = deque(map(plain, window), maxlen=window_size)
        self.episodes, self.log = episodes, log
        self._start_rollout()

    def _start_rollout(self) -> None:
        self._t0, self._steps, self._reward, self._terms = time.perf_counter(), 0, 0.0, {}

    def _on_rollout_start(self) -> None:
        self._start_rollout()

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            for name, value in info["reward_terms"].items():
                self._terms[name] = self._terms.get(name, 0.0) + value
            if done:
                self.window.append(plain(info["episode_summary"]))
                self.episodes += 1
        self._steps += len(self.locals["dones"])
        normaliser = self.model.get_vec_normalize_env()
        paid = self.locals["rewards"] if normaliser is None else normaliser.get_original_reward()
        self._reward += float(np.sum(paid))
        return True

    def _on_rollout_end(self) -> None:
        episodes = list(self.window)
        row = {
            "stage": self.stage,
            "iteration": self.num_timesteps // self.iteration_steps,
            "timesteps": self.num_timesteps,
            "episodes": self.episodes,
            **window_means(episodes),
            "bottle_fell": float(np.mean([e["bottle_fell"] for e in episodes])) if episodes else float("nan"),
            "reward": self._reward / self._steps,
            "steps_per_s": self._steps / max(time.perf_counter() - self._t0, 1e-9),
            **{TERM_PREFIX + name: total / self._steps for name, total in self._terms.items()},
        }
        append_row(self.csv_path, row)
        for key, value in row.items():
            if key not in ("stage", "iteration", "timesteps"):
                self.logger.record(f"curriculum/{key}", value)
        self.log(
            f"stage {self.stage} iteration {row['iteration']}: {row['timesteps']} steps, {self.episodes} "
            f"episodes, success {row['success']:.2f} (honest {row['honest_success']:.2f}), "
            f"reward {row['reward']:.3f}, {row['steps_per_s']:.1f} steps/s"
        )


def append_row(path: Path, row: dict) -> None:
    """Append ``row``; a new file gets the row's keys as its header, an existing one keeps its own (a run
    resumed from before a column was added writes the columns it has)."""
    new = not path.exists()
    if new:
        fields = list(row)
    else:
        with path.open(newline="") as handle:
            fields = next(csv.reader(handle))
    with path.open("a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, extrasaction="ignore")
        if new:
            writer.writeheader()
        writer.writerow(row)


def keep_iterations(path: Path, last: int) -> None:
    """Drop the rows after iteration ``last`` (written after the checkpoint a run resumes from)."""
    if not path.exists():
        return
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        fields, rows = reader.fieldnames, [row for row in reader if int(row["iteration"]) <= last]

    def write(handle) -> None:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)

    write_atomic(path, write, binary=False)
