"""Object understanding: how much the object state O varies in the dataset, and how well each pre-trained
variant that reconstructs O recovers it on held-out frames, against predicting the training mean.

Prints one JSON object and, with ``--out``, also writes it atomically:

* ``spread``: the standard deviation of each O component over the dataset's frames (position in the camera
  frame, cm; rotation vector, deg; width, height and depth, cm), and its range (1st to 99th percentile);
* ``variants``: for each O-reconstructing variant with an ``encoder.pt`` under the profile's artifacts, the
  mean validation error of the "training mean" predictor and of the model with every token visible (as the
  RL encoder sees a frame), in position (cm), rotation (deg) and size (cm), and their ratio;
* ``targets`` (issue 14): VTAO's ratio <= 1/2 in position and rotation, <= 1/3 in size.

Usage: ``python benchmarks/object_understanding.py [--config config/default.yaml] [--out FILE]``, after the
workflow has built the profile's dataset and pre-trained its variants.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import h5py
import numpy as np
from bench_common import check_target, emit_json  # noqa: E402

from vtao_lib.config import load_config
from vtao_lib.experiments import get_variant
from vtao_lib.figures.pretrain import object_error_table, object_errors
from vtao_lib.models.encoder import load_model

ROOT = Path(__file__).resolve().parents[1]
COMPONENTS = (
    ("x_cm", 100.0), ("y_cm", 100.0), ("z_cm", 100.0),
    ("rx_deg", np.degrees(1.0)), ("ry_deg", np.degrees(1.0)), ("rz_deg", np.degrees(1.0)),
    ("width_cm", 100.0), ("height_cm", 100.0), ("depth_cm", 100.0),
)  # fmt: skip
ERRORS = ("position_cm", "rotation_deg", "size_cm")
TARGETS = {"position_cm": ("<=", 0.5), "rotation_deg": ("<=", 0.5), "size_cm": ("<=", 1 / 3)}
TARGET_VARIANT = "VTAO"


def object_states(dataset: Path) -> np.ndarray:
    """[N, 9] object state of every frame of the dataset (all trajectories)."""
    with h5py.File(dataset, "r") as f:
        return np.concatenate([f["data"][name]["object_state"][()] for name in f["data"]])


def spread(states: np.ndarray) -> dict:
    """Per component of [N, 9] states: std and the 1st-99th percentile range, in cm and deg."""
    out = {}
    for k, (name, unit) in enumerate(COMPONENTS):
        values = states[:, k] * unit
        lo, hi = np.percentile(values, [1, 99])
        out[name] = {
            "std": round(float(values.std()), 3),
            "p01_p99": [round(float(lo), 3), round(float(hi), 3)],
        }
    return out


def variant_errors(encoder: Path, dataset: Path, seed: int) -> dict:
    """Mean validation errors of the training mean and of the model (full input), and their ratios."""
    table = object_error_table(object_errors(load_model(encoder), dataset, seed=seed))
    mean = {e: float(table.loc["training mean", f"{e} mean"]) for e in ERRORS}
    model = {e: float(table.loc["model, full input", f"{e} mean"]) for e in ERRORS}
    return {
        "training_mean": {e: round(v, 3) for e, v in mean.items()},
        "model": {e: round(v, 3) for e, v in model.items()},
        "ratio": {e: round(model[e] / mean[e], 3) for e in ERRORS},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "config" / "default.yaml"))
    parser.add_argument(
        "--artifacts", default=str(ROOT / "artifacts"), help="the workflow's artifacts folder"
    )
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    cfg = load_config(args.config)
    art = Path(args.artifacts) / cfg.name
    dataset = art / "dataset" / "vtao.h5"
    if not dataset.is_file():
        sys.exit(f"{dataset}: no dataset; run the workflow's dataset rule for profile {cfg.name!r} first")
    result = {
        "config": args.config,
        "profile": cfg.name,
        "dataset": str(dataset),
        "spread": spread(object_states(dataset)),
    }
    variants = {}
    for name in cfg.variants:
        encoder = art / "pretrain" / name / "encoder.pt"
        if get_variant(name).object and encoder.is_file():
            variants[name] = variant_errors(encoder, dataset, cfg.seed)
    result["variants"] = variants
    if TARGET_VARIANT in variants:
        ratios = variants[TARGET_VARIANT]["ratio"]
        result["targets"] = {e: check_target(TARGETS, e, ratios[e]) for e in ERRORS}
    emit_json(result, args.out)


if __name__ == "__main__":
    main()
