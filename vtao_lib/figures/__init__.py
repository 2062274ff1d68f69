"""Saving figures reproducibly: fixed pixel sizes, no "Software" PNG chunk, atomic writes."""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from vtao_lib.atomic import write_atomic

DPI = 100


def new_figure(px: tuple[int, int]) -> Figure:
    """A pyplot-free Agg figure of ``px`` = (width, height) pixels."""
    fig = Figure(figsize=(px[0] / DPI, px[1] / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | os.PathLike) -> Path:
    """Write ``fig`` to ``path`` atomically, without the "Software" text chunk; returns the path."""
    # open() creates the file with the umask's permissions, unlike mkstemp's 0600
    return write_atomic(path, lambda f: fig.savefig(f, format="png", dpi=DPI, metadata={"Software": None}))
