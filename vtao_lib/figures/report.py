"""The report's figures: Fig. 4's training curves and evaluation bars, Fig. 5's ablation panels, the honest
success per bottle and montages of the pre-training reconstructions.

Statistics come from ``vtao_lib.eval.stats``. Every figure is a deterministic PNG with a "Title" and the
caller's provenance (``vtao_lib.figures.save_png``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from PIL import Image

from vtao_lib.eval.stats import METRICS, NORMAL_PHYSICS, SPLITS, round_half_up, seed_curve
from vtao_lib.eval.tables import NOT_RUN, TABLE2_NAMES, data_sources
from vtao_lib.experiments import TABLE1_METHODS
from vtao_lib.figures import new_figure, save_png

ABLATION_PANELS = (
    ("Bimanual pre-training", ("v1", "v2", "v3", "v4", "VTAO")),
    ("Action prediction horizon", ("v1", "v5", "v6")),
    ("Number of action tokens", ("v1", "v7", "v8")),
)

"""Fig. 5's panels: title and methods (v1, the reference, first so that it keeps its colour)."""

TRAINING_PX = (1200, 600)

ABLATION_PX = (1500, 520)

BARS_PX = (1200, 560)

HEATMAP_COLUMN_PX, HEATMAP_ROW_PX = 62, 34

MONTAGE_TILE_PX = (600, 480)

TAB10 = matplotlib.colormaps["tab10"].colors


def _plot_runs(ax, runs: Mapping[int, Sequence], label: str, color) -> set[int]:
    """Mean over seeds of the training success (solid, band min-max) and honest success (dashed);
    returns the stage switches."""
    curves, switches = {}, set()
    for seed, paths in sorted(runs.items()):
        curve, switch = seed_curve(paths)
        curves[seed] = curve.set_index("x")
        switches |= {switch} - {None}
    for metric, style in zip(METRICS, ("--", "-"), strict=True):
        table = pd.concat({seed: c[metric] for seed, c in curves.items()}, axis=1)
        ax.plot(table.index, table.mean(axis=1), style, color=color, lw=1.4)
        if metric == "success" and len(curves) > 1:
            ax.fill_between(table.index, table.min(axis=1), table.max(axis=1), color=color, alpha=0.15, lw=0)
    ax.plot([], [], "-", color=color, label=label)
    return switches


def _style_training_axes(ax, switches: set[int]) -> None:
    for k, switch in enumerate(sorted(switches)):
        ax.axvline(switch, color="grey", lw=1.0, ls=":", label="stage 1 | stage 2" if k == 0 else None)
    ax.plot([], [], "-", color="k", label="success (> 4 rad)")
    ax.plot([], [], "--", color="k", label="honest success")
    ax.set_ylim(-2, 102)
    ax.set_xlabel("iteration (stage 1, then stage 2)")
    ax.grid(alpha=0.3)


def training_curves(
    progress_paths_by_method: Mapping[str, Mapping[int, Sequence]],
    path: str | os.PathLike,
    provenance: Mapping,
) -> Path:
    """Fig. 4 left: training success per iteration, one colour per method with runs (mean over seeds,
    band min-max), honest success dashed; a dotted line at the stage switch."""
    runs = {m: r for m, r in progress_paths_by_method.items() if r}
    if not runs:
        raise ValueError("no training runs to plot")
    fig = new_figure(TRAINING_PX)
    ax = fig.add_axes((0.07, 0.1, 0.72, 0.82))
    switches = set()
    for k, (method, by_seed) in enumerate(runs.items()):
        switches |= _plot_runs(ax, by_seed, method, TAB10[k % len(TAB10)])
    _style_training_axes(ax, switches)
    ax.set_ylabel("training success, last 10 episodes (%)")
    ax.set_title("Training process (Fig. 4 left)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return save_png(fig, path, provenance, "training success per iteration (Fig. 4 left)")


def ablation_panels(
    progress_paths_by_method: Mapping[str, Mapping[int, Sequence]],
    path: str | os.PathLike,
    provenance: Mapping,
    aliases: Mapping[str, str] | None = None,
) -> Path:
    """Fig. 5: the training success of :data:`ABLATION_PANELS`, one panel each; a method without runs
    takes its alias's (labelled "v1 (= VTA)") or is named under the panel's title as not run."""
    panel_methods = dict.fromkeys(m for _, methods in ABLATION_PANELS for m in methods)
    available = [m for m, runs in progress_paths_by_method.items() if runs]
    sources = data_sources(panel_methods, available, aliases)
    fig = new_figure(ABLATION_PX)
    axes = fig.subplots(1, len(ABLATION_PANELS), sharey=True)
    for ax, (title, methods) in zip(axes, ABLATION_PANELS, strict=True):
        switches = set()
        for k, method in enumerate(methods):
            source = sources[method]
            if source is not None:
                label = TABLE2_NAMES.get(method, method) + ("" if source == method else f" (= {source})")
                switches |= _plot_runs(ax, progress_paths_by_method[source], label, TAB10[k])
        _style_training_axes(ax, switches)
        missing = [m for m in methods if sources[m] is None]
        ax.set_title(title + (f"\n{NOT_RUN}: {', '.join(missing)}" if missing else ""), fontsize=10)
        if len(missing) < len(methods):
            ax.legend(fontsize=7, loc="upper left")
        else:
            ax.set_xticks([])
            ax.text(0.5, 0.5, NOT_RUN, transform=ax.transAxes, ha="center", color="grey", fontsize=14)
    axes[0].set_ylabel("training success, last 10 episodes (%)")
    fig.tight_layout()
    return save_png(fig, path, provenance, "training success of the ablations (Fig. 5)")


def evaluation_bars(
    aggregated: pd.DataFrame,
    path: str | os.PathLike,
    provenance: Mapping,
    methods: Sequence[str] = TABLE1_METHODS,
) -> Path:
    """Fig. 4 right: per method four bars, honest success (solid) and success (pale) on seen (green) and
    unseen (red) bottles, with the bootstrap interval; methods without data are marked "not run"."""
    normal = aggregated[aggregated.substeps_factor == NORMAL_PHYSICS].set_index(["method", "split"])
    fig = new_figure(BARS_PX)
    ax = fig.add_axes((0.07, 0.1, 0.9, 0.82))
    x, width = np.arange(len(methods)), 0.2
    bars = [(split, metric) for split in SPLITS for metric in METRICS]
    for k, (split, metric) in enumerate(bars):
        rows = normal.reindex([(m, split) for m in methods])
        mean = rows[f"{metric}_mean"].to_numpy(float)
        err = np.abs(rows[[f"{metric}_low", f"{metric}_high"]].to_numpy(float).T - mean)
        colour, honest = ("tab:green" if split == "seen" else "tab:red"), metric == "honest_success"
        label = f"{split}, {'honest success' if honest else 'success (> 4 rad)'}"
        offset = (k - (len(bars) - 1) / 2) * width
        ax.bar(
            x + offset, np.nan_to_num(mean), width, color=colour, alpha=1.0 if honest else 0.35, label=label
        )
        ax.errorbar(x + offset, mean, yerr=err, fmt="none", ecolor="k", lw=0.8, capsize=2)
    for k, method in enumerate(methods):
        if method not in normal.index.get_level_values("method"):
            ax.text(k, 2, NOT_RUN, ha="center", va="bottom", rotation=90, fontsize=8, color="grey")
    ax.set_xticks(x, methods)
    ax.set_ylim(0, 100)
    ax.set_ylabel("evaluation success (%)")
    ax.set_title("Evaluation results (Fig. 4 right): mean over seeds, 95 % bootstrap interval")
    ax.legend(fontsize=8, ncols=2, loc="upper left")
    ax.grid(alpha=0.3, axis="y")
    return save_png(fig, path, provenance, "evaluation success per method (Fig. 4 right)")


def _axes_px(fig: Figure, box: tuple[float, float, float, float]):
    """Axes at ``box`` = (left, bottom, width, height) in pixels of ``fig``."""
    width, height = fig.bbox.width, fig.bbox.height
    return fig.add_axes((box[0] / width, box[1] / height, box[2] / width, box[3] / height))


def bottle_heatmap(
    rates_per_bottle: pd.DataFrame,
    path: str | os.PathLike,
    provenance: Mapping,
    methods: Sequence[str] | None = None,
) -> Path:
    """Honest success (%) per method (rows: ``methods`` or the data's order) and bottle (seen, then
    unseen), mean over seeds, normal physics; each cell annotated, blank where not evaluated."""
    rates = rates_per_bottle[rates_per_bottle.substeps_factor == NORMAL_PHYSICS]
    methods = list(methods or dict.fromkeys(rates.method))
    split_of = rates.drop_duplicates("bottle").set_index("bottle")["split"]
    bottles = [b for split in SPLITS for b in sorted(split_of[split_of == split].index)]
    grid = (
        rates.groupby(["method", "bottle"])["honest_success"]
        .mean()
        .unstack()
        .reindex(methods, columns=bottles)
    )
    values = grid.to_numpy(float)
    cells_px = (HEATMAP_COLUMN_PX * len(bottles), HEATMAP_ROW_PX * len(methods))
    fig = new_figure((cells_px[0] + 200, cells_px[1] + 130))
    ax = _axes_px(fig, (110, 70, *cells_px))
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.9")
    image = ax.imshow(np.ma.masked_invalid(values), cmap=cmap, vmin=0, vmax=100, aspect="auto")
    for (i, j), value in np.ndenumerate(values):
        if np.isfinite(value):
            colour = "k" if value > 60 else "w"
            ax.text(j, i, f"{round_half_up(value)}", ha="center", va="center", fontsize=8, color=colour)
    seen = int((split_of == "seen").sum())
    if 0 < seen < len(bottles):
        ax.axvline(seen - 0.5, color="w", lw=3)
    ax.set_xticks(range(len(bottles)), [f"{b}\n{split_of[b]}" for b in bottles], fontsize=8)
    ax.set_yticks(range(len(methods)), methods)
    ax.set_title("Honest success (%) per bottle, mean over seeds (grey: not evaluated)", fontsize=10)
    fig.colorbar(image, cax=_axes_px(fig, (cells_px[0] + 125, 70, 15, cells_px[1])))
    return save_png(fig, path, provenance, "honest success per method and bottle")


def reconstruction_montage(
    figure_paths: Mapping[str, str | os.PathLike],
    path: str | os.PathLike,
    provenance: Mapping,
    columns: int = 3,
) -> Path:
    """The given PNGs (label -> path, e.g. the pre-training reconstructions ``pretrain_{variant}_image.png``)
    tiled ``columns`` wide, each scaled into a fixed tile under its label."""
    if not figure_paths:
        raise ValueError("no figures to tile")
    rows = math.ceil(len(figure_paths) / columns)
    width, height = MONTAGE_TILE_PX
    fig = new_figure((columns * width, rows * height))
    for k, (label, figure_path) in enumerate(figure_paths.items()):
        row, col = divmod(k, columns)
        ax = fig.add_axes((col / columns, 1 - (row + 1) / rows, 1 / columns, (1 - 30 / height) / rows))
        with Image.open(figure_path) as image:
            ax.imshow(np.asarray(image.convert("RGB")))
        ax.set_axis_off()
        fig.text(
            (col + 0.5) / columns, 1 - (row + 10 / height) / rows, label, ha="center", va="top", fontsize=11
        )
    return save_png(fig, path, provenance, "pre-training figures: " + ", ".join(figure_paths))
