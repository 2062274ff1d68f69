"""Training statistics as the paper defines them, gathered from the env's episode summaries.

Training success per PPO iteration is the moving average over the last ten finished episodes across all
parallel environments (paper, Experiments A); the same window gives honest success (gate v2, judged at
every substep, ``sim/honesty.py``; gate v1's beside it) and the physics-honesty figures.
"""

from __future__ import annotations

import csv
import os
import time
from collections import deque
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

WINDOW = 10  # episodes in the moving average (paper)
COLUMNS = (
    "stage", "iteration", "timesteps", "episodes", "success", "honest_success", "cap_angle",
    "explained_fraction", "max_penetration", "max_contact_force", "peak_cap_speed", "steps_per_s",
    "honest_success_v1", "stick_fraction", "peak_cap_contact_force", "peak_hinge_speed",
    "peak_hand_joint_speed",
)  # fmt: skip
MEANS = (
    "success", "honest_success", "cap_angle", "explained_fraction", "max_penetration", "max_contact_force",
    "peak_cap_speed", "honest_success_v1", "stick_fraction", "peak_cap_contact_force", "peak_hinge_speed",
    "peak_hand_joint_speed",
)  # fmt: skip


class EpisodeStatsCallback(BaseCallback):
    """Append one row of moving-average episode statistics to a CSV after every PPO rollout."""

    def __init__(self, csv_path: str | Path, stage: int):
        super().__init__()
        self.csv_path, self.stage = Path(csv_path), stage
        self.window: deque[dict] = deque(maxlen=WINDOW)
        self.episodes = 0
        self.rows: list[dict] = []
        self._t0 = time.perf_counter()
        self._steps0 = 0

    def _on_training_start(self) -> None:
        self._t0, self._steps0 = time.perf_counter(), self.num_timesteps

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            if done and "episode_summary" in info:
                self.window.append(info["episode_summary"])
                self.episodes += 1
        return True

    def _on_rollout_end(self) -> None:
        elapsed = time.perf_counter() - self._t0
        row = {
            "stage": self.stage,
            "iteration": len(self.rows) + 1,
            "timesteps": self.num_timesteps,
            "episodes": self.episodes,
            **window_means(list(self.window)),
            "steps_per_s": (self.num_timesteps - self._steps0) / max(elapsed, 1e-9),
        }
        self.rows.append(row)
        append_csv_row(self.csv_path, row)


def window_means(summaries: list[dict]) -> dict[str, float]:
    """Means over episode summaries (NaN when there are none)."""
    if not summaries:
        return {k: float("nan") for k in MEANS}
    return {k: float(np.mean([float(s[k]) for s in summaries])) for k in MEANS}


def append_csv_row(path: Path, row: dict, columns: tuple[str, ...] = COLUMNS) -> None:
    """Append a row of ``columns`` (with a header for a new file; an existing file keeps its own header's
    columns, e.g. a run resumed from before a column was added), flushed to disk at once."""
    new = not path.exists()
    if not new:
        with open(path, newline="") as handle:
            header = next(csv.reader(handle), None)
        columns = tuple(header) if header else columns
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        if new:
            writer.writeheader()
        writer.writerow({k: row.get(k, "") for k in columns})
        handle.flush()
        os.fsync(handle.fileno())
