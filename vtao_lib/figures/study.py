"""The learnability study's training curves, with the honesty figures against their limits (frames of a
policy: ``figures.rl.rollout_strip``)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from vtao_lib.config import HonestyConfig
from vtao_lib.figures import new_figure, save_png

CURVES_PX = (1200, 900)


def plot_training_curves(
    curve: pd.DataFrame,
    evals: Sequence[dict],
    honesty: HonestyConfig,
    path: str | os.PathLike,
    provenance: Mapping,
) -> Path:
    """Four panels over environment steps, stages side by side: success (raw and honest, training moving
    average and deterministic evaluations), cap angle, explained fraction, penetration and contact force
    against the honesty limits of ``honesty``."""
    fig = new_figure(CURVES_PX)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    curve = curve.copy()
    offset = curve.loc[curve.stage == 1, "timesteps"].max() if (curve.stage == 2).any() else 0
    curve["step"] = curve.timesteps + np.where(curve.stage == 2, offset, 0)
    ev = pd.DataFrame(list(evals))
    if len(ev):
        ev["step"] = ev.timesteps + np.where(ev.stage == 2, offset, 0)
    ax = axes[0]
    ax.plot(curve.step, curve.success, label="success (train, last 10 episodes)", color="tab:blue")
    ax.plot(curve.step, curve.honest_success, label="honest success (train)", color="tab:green")
    if len(ev):
        ax.plot(ev.step, ev.success, "o--", label="success (eval)", color="tab:blue")
        ax.plot(ev.step, ev.honest_success, "s--", label="honest success (eval)", color="tab:green")
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("success rate")
    axes[1].plot(curve.step, curve.cap_angle, color="tab:orange", label="cap angle at episode end")
    success = honesty.success_angle
    axes[1].axhline(success, color="k", lw=0.8, ls=":", label=f"success: {success:g} rad")
    axes[1].set_ylabel("rad")
    axes[2].plot(curve.step, curve.explained_fraction, color="tab:purple", label="explained fraction")
    axes[2].axhline(honesty.min_explained_fraction, color="k", lw=0.8, ls=":", label="honesty limit")
    axes[2].set_ylabel("fraction of rotation")
    ax = axes[3]
    ax.plot(curve.step, 1000 * curve.max_penetration, color="tab:red", label="max penetration (mm)")
    ax.plot(curve.step, curve.max_contact_force, color="tab:brown", label="max contact force (N)")
    ax.axhline(1000 * honesty.max_penetration, color="tab:red", lw=0.8, ls=":")
    ax.axhline(honesty.max_contact_force, color="tab:brown", lw=0.8, ls=":")
    for ax in axes:
        if offset:
            ax.axvline(offset, color="grey", lw=1.0, label="stage 1 | stage 2")
        ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel("environment steps (stage 1, then stage 2)")
    fig.tight_layout()
    return save_png(fig, path, provenance)
