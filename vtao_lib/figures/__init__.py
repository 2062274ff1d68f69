"""Saving figures reproducibly: fixed pixel sizes, atomic writes and the artifact's provenance in the PNG.

Every PNG is written by :func:`save_png` with the text chunk "Description" = the provenance dict
(``vtao_lib.provenance.provenance``: commit, resolved config, created_by) as JSON (sorted keys, ASCII), an
optional "Title" and no "Software" chunk, so equal figures and provenance give equal bytes;
:func:`png_provenance` reads it back.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from vtao_lib.atomic import write_atomic

DPI = 100

PROVENANCE_KEYS = ("commit", "config", "created_by")


def new_figure(px: tuple[int, int]) -> Figure:
    """A pyplot-free Agg figure of ``px`` = (width, height) pixels."""
    fig = Figure(figsize=(px[0] / DPI, px[1] / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, path: str | os.PathLike, provenance: Mapping, title: str | None = None) -> Path:
    """Write ``fig`` to ``path`` atomically with ``provenance`` (which must hold commit, config and
    created_by) as its Description chunk; returns the path."""
    missing = [key for key in PROVENANCE_KEYS if key not in provenance]
    if missing:
        raise ValueError(
            f"{path}: the figure's provenance lacks {missing}; expected the keys {PROVENANCE_KEYS}"
        )
    metadata = {"Software": None, "Description": json.dumps(dict(provenance), sort_keys=True)}
    if title is not None:
        metadata["Title"] = title
    # open() creates the file with the umask's permissions, unlike mkstemp's 0600
    return write_atomic(path, lambda f: fig.savefig(f, format="png", dpi=DPI, metadata=metadata))


def png_provenance(path: str | os.PathLike) -> dict:
    """The provenance dict a :func:`save_png` PNG carries."""
    with Image.open(path) as image:
        return json.loads(image.text["Description"])
