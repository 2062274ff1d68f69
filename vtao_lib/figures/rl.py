"""Figures of one curriculum run (notebooks/03_rl.ipynb): curves per PPO iteration and a rollout strip.

The curves read the rows of ``vtao_lib.rl.curriculum.progress`` (both stages, stage 2 drawn after stage
1 on one iteration axis); the strip shows the frames of ``vtao_lib.rl.rollout.rollout_frames``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.ticker import MaxNLocator

from vtao_lib.config import HonestyConfig
from vtao_lib.figures import new_figure, save_png
from vtao_lib.rl.iteration_log import TERM_PREFIX

CURVES_PX, HONESTY_PX = (1000, 450), (1100, 750)
FRAME_PX, TACTILE_PX, CAPTION_PX = 170, 40, 34
SENSORS_PER_HAND = 20
FEW_POINTS = 30  # a run with at most this many iterations draws a marker at each


def curriculum_axis(rows: pd.DataFrame) -> tuple[np.ndarray, int | None]:
    """Iteration numbers on one axis (stage 2 continues after stage 1's last) and the stage boundary."""
    offset = int(rows.loc[rows.stage == 1, "iteration"].max()) if (rows.stage == 1).any() else 0
    x = rows.iteration.to_numpy() + np.where(rows.stage == 2, offset, 0)
    return x, offset if (rows.stage == 2).any() and offset else None


def _colors(n: int) -> list:
    """``n`` distinct colours (tab10, then tab20)."""
    return list(colormaps["tab10" if n <= 10 else "tab20"].colors[:n])


def _plot_stages(ax, rows: pd.DataFrame, x: np.ndarray, values, label: str, *fmt, **style) -> None:
    """One line per stage (none across the boundary), labelled once; a curve with no value (no episode
    finished in the run's iterations, as in a smoke run) says so in its label and on the axes."""
    values = np.asarray(values, dtype=float)
    if not np.isfinite(values).any():
        label = f"{label}: no value (no episode finished)"
        if not ax.texts:
            note = "no episode finished in these iterations"
            ax.text(0.5, 0.5, note, transform=ax.transAxes, ha="center", bbox={"fc": "white", "ec": "none"})
    for k, stage in enumerate(sorted(rows.stage.unique())):
        at = (rows.stage == stage).to_numpy()
        ax.plot(x[at], values[at], *fmt, label=label if k == 0 else None, **style)


def _decorate(ax, x: np.ndarray, boundary: int | None, ylabel: str) -> None:
    """The stage boundary, labels, and x limits half an iteration beyond the first and the last (whole
    iterations as ticks)."""
    if len(x):
        ax.set_xlim(x.min() - 0.5, x.max() + 0.5)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if boundary is not None:
        ax.axvline(boundary + 0.5, color="k", ls="--", lw=0.8, label="stage 1 | stage 2")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")


def success_curves(rows: pd.DataFrame, window: int, path: str | os.PathLike, provenance: Mapping) -> Path:
    """Training success and honest success per iteration (moving average of the last ``window`` episodes)."""
    fig = new_figure(CURVES_PX)
    ax = fig.subplots()
    x, boundary = curriculum_axis(rows)
    _plot_stages(ax, rows, x, rows.success, f"success (last {window} episodes)", "o-", ms=3, color="tab:blue")
    _plot_stages(
        ax, rows, x, rows.honest_success, "honest success (same window)", "s--", ms=3, color="tab:green"
    )
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("PPO iteration (stage 1, then stage 2)")
    _decorate(ax, x, boundary, "success rate")
    fig.tight_layout()
    return save_png(fig, path, provenance)


def reward_curves(rows: pd.DataFrame, path: str | os.PathLike, provenance: Mapping) -> Path:
    """The mean per-step reward and each of its terms per iteration (stage 2 has other left-hand terms)."""
    fig = new_figure(CURVES_PX)
    ax = fig.subplots()
    x, boundary = curriculum_axis(rows)
    points = {"marker": "o", "ms": 3} if len(rows) <= FEW_POINTS else {}
    _plot_stages(ax, rows, x, rows.reward, "reward (sum of the terms)", color="k", lw=2.0, **points)
    terms = [c for c in rows.columns if c.startswith(TERM_PREFIX)]
    for column, color in zip(terms, _colors(len(terms)), strict=True):
        label = column.removeprefix(TERM_PREFIX)
        _plot_stages(ax, rows, x, rows[column], label, color=color, lw=1.0, **points)
    ax.set_xlabel("PPO iteration (stage 1, then stage 2)")
    _decorate(ax, x, boundary, "mean per env step")
    fig.tight_layout()
    return save_png(fig, path, provenance)


def honesty_curves(
    rows: pd.DataFrame, honesty: HonestyConfig, path: str | os.PathLike, provenance: Mapping
) -> Path:
    """Cap angle, explained fraction, penetration and contact force (window means) against their limits."""
    fig = new_figure(HONESTY_PX)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    x, boundary = curriculum_axis(rows)
    panels = (
        ("cap_angle", 1.0, honesty.success_angle, "cap angle at episode end", "rad", "success"),
        ("explained_fraction", 1.0, honesty.min_explained_fraction, "explained fraction", "share", "min"),
        ("max_penetration", 1000.0, 1000.0 * honesty.max_penetration, "max penetration", "mm", "max"),
        ("max_contact_force", 1.0, honesty.max_contact_force, "max contact force", "N", "max"),
    )
    for ax, (column, scale, limit, label, unit, kind) in zip(axes, panels, strict=True):
        _plot_stages(ax, rows, x, scale * rows[column], label, "o-", ms=3, color="tab:purple")
        ax.axhline(limit, color="tab:red", lw=0.9, ls=":", label=f"honesty {kind}: {limit:g} {unit}")
        _decorate(ax, x, boundary, unit)
    for ax in axes[2:]:
        ax.set_xlabel("PPO iteration (stage 1, then stage 2)")
    fig.tight_layout()
    return save_png(fig, path, provenance)


def rollout_strip(frames: Sequence[dict], path: str | os.PathLike, provenance: Mapping) -> Path:
    """Ego frames of a rollout, each over its tactile readout (rows: right hand, left hand; lit = 1)."""
    n, height = len(frames), FRAME_PX + TACTILE_PX + CAPTION_PX
    fig = new_figure((FRAME_PX * n, height))
    for k, frame in enumerate(frames):
        image = fig.add_axes((k / n, (TACTILE_PX + CAPTION_PX) / height, 1 / n, FRAME_PX / height))
        image.imshow(frame["rgb"], interpolation="nearest")
        image.set_axis_off()
        tactile = np.asarray(frame["tactile"]).reshape(2, SENSORS_PER_HAND)  # [hand (right, left), sensor]
        readout = fig.add_axes((k / n + 0.05 / n, CAPTION_PX / height, 0.9 / n, 0.8 * TACTILE_PX / height))
        readout.imshow(tactile, cmap="Greys", vmin=0, vmax=1, aspect="auto", interpolation="nearest")
        readout.set_xticks([])
        readout.set_yticks([0, 1], ["R", "L"], fontsize=6)
        outcome = "honest success" if frame["honest_success"] else "success" if frame["success"] else ""
        caption = f"step {frame['step']}: cap {frame['cap_angle']:.2f} rad\n{outcome}"
        fig.text((k + 0.5) / n, 0.02, caption, ha="center", va="bottom", fontsize=7)
    return save_png(fig, path, provenance)
