"""The curves of a very short curriculum run (a smoke run: one iteration a stage, no episode finished):
x limits round the iterations, a marker at each point, and the empty success curve said to be empty."""

import numpy as np
import pandas as pd
import pytest

from vtao_lib.figures import rl as rl_figures

MADE_BY = {"commit": "0123abc", "config": "seed: 0\n", "created_by": "tests/test_rl_figures.py"}

# One iteration a stage; no episode finished, so the per-episode columns are NaN.
ROWS = pd.DataFrame(
    {
        "stage": [1, 2],
        "iteration": [1, 1],
        "reward": [0.5, -0.25],
        "reward_right_angle": [0.25, -0.5],
        "success": [np.nan, np.nan],
        "honest_success": [np.nan, np.nan],
    }
)


@pytest.fixture
def figures(monkeypatch, tmp_path):
    """The figures the plotting functions save, drawn."""
    saved = []

    def keep(fig, path, provenance):
        fig.canvas.draw()
        saved.append(fig)
        return path

    monkeypatch.setattr(rl_figures, "save_png", keep)
    return saved


def test_the_short_run_keeps_its_iterations_in_view(figures, tmp_path):
    rl_figures.success_curves(ROWS, 20, tmp_path / "curves.png", MADE_BY)
    rl_figures.reward_curves(ROWS, tmp_path / "rewards.png", MADE_BY)
    for fig in figures:
        assert fig.axes[0].get_xlim() == (0.5, 2.5)  # iterations 1 and 2 (stage 2's first), half a step out
        ticks = [t for t in fig.axes[0].get_xticks() if 0.5 <= t <= 2.5]
        assert ticks == [1, 2]
    (text,) = figures[0].axes[0].texts
    assert text.get_text() == "no episode finished in these iterations"
    labels = figures[0].axes[0].get_legend_handles_labels()[1]
    assert labels[0] == "success (last 20 episodes): no value (no episode finished)"


def test_each_reward_point_is_drawn(figures, tmp_path):
    rl_figures.reward_curves(ROWS, tmp_path / "rewards.png", MADE_BY)
    fig = figures[0]
    ax = fig.axes[0]
    pixels = np.asarray(fig.canvas.buffer_rgba())[..., :3]  # (H, W, 3)
    height = pixels.shape[0]
    for x, reward in ((1, 0.5), (2, -0.25)):  # the black reward curve, one point a stage
        col, row = ax.transData.transform((x, reward))
        patch = pixels[int(height - row) - 1 : int(height - row) + 2, int(col) - 1 : int(col) + 2]
        assert np.median(patch) < 60, f"no dark marker at iteration {x}: {patch.reshape(-1, 3).tolist()}"
