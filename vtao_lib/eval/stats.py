"""The evaluation's statistics: success rates per seed, their mean, spread and bootstrap interval.

Inputs, written by the RL rules:

* per-episode evaluation CSVs, ``results/<profile>/eval/{method}/{seed}.csv``, with :data:`EPISODE_COLUMNS`
  (``success``: cap turned more than 4 rad, the paper's definition; ``honest_success``: a success that
  passes gate v2, judged at every substep (``sim/honesty.py``: the rotation explained and turned by
  sticking contacts, penetration, single-contact forces, the cap's and the joints' speeds, the bottle held),
  ``gate_failures`` naming the checks an episode broke (";"-separated), ``honest_success_v1`` the gate before;
  ``substeps_factor`` 1 is normal physics, the robustness check doubles the substeps), each with the run
  record ``<seed>.json`` beside it (``vtao_lib.eval.protocol.run_record``);
* per-iteration training CSVs, ``{rl_dir}/{method}/{seed}/stage{1,2}/progress.csv``, with at least
  :data:`PROGRESS_COLUMNS` (success and honest success: fractions, moving averages over the last ten
  episodes across envs, the paper's training success; NaN before the first episode ends).

:func:`success_rates` gives each (method, seed, split, substeps_factor) its success and honest success in %
of its episodes. :func:`aggregate` gives each (method, split, substeps_factor) the mean and the sample
standard deviation (ddof=1) of the per-seed rates, written like the paper ("63±4", rounded half up to
integers; one seed: "63 (1 seed)"), and a 95 % percentile bootstrap interval of the mean over seeds and
episodes. The bootstrap, for each (method, split, substeps_factor) and each metric with a fresh
``numpy.random.default_rng(seed)``, S seeds in seed order, seed s with n_s episodes of which k_s count:
``drawn = rng.integers(0, S, size=(n_boot, S))`` resamples the seeds with replacement; then each drawn
seed's n_s episodes are resampled with replacement, whose number of successes is Binomial(n_s, k_s/n_s),
drawn by one ``rng.binomial(n[drawn], k[drawn] / n[drawn])`` (C order); a replicate is the mean over its S
drawn seeds of successes / n_s, in %; the interval is ``np.percentile(replicates, [2.5, 97.5])``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

EPISODE_COLUMNS = (
    "method", "seed", "bottle", "split", "episode", "substeps_factor", "cap_angle", "explained_fraction",
    "max_penetration", "max_contact_force", "success", "honest_success", "honest_success_v1", "gate_failures",
    "stick_fraction", "peak_cap_contact_force", "peak_body_contact_force", "peak_hinge_speed",
    "peak_hand_joint_speed", "max_hand_contact_force", "max_bottle_tilt", "max_bottle_shift",
)  # fmt: skip

PROGRESS_COLUMNS = (
    "stage", "iteration", "timesteps", "episodes", "success", "honest_success", "cap_angle",
    "explained_fraction", "max_penetration", "max_contact_force", "steps_per_s",
)  # fmt: skip

SPLITS = ("seen", "unseen")

METRICS = ("honest_success", "success")  # tables and figures lead with honest success

HITS = {"honest_success": "honest_successes", "success": "successes"}

NORMAL_PHYSICS = 1

BOOL_WORDS = {"true": True, "false": False, "1": True, "0": False, "1.0": True, "0.0": False}


def read_checked_csv(path: str | os.PathLike, columns: Sequence[str]) -> pd.DataFrame:
    """The CSV at ``path``; ValueError naming the file when it lacks one of ``columns`` or has no rows."""
    path = Path(path)
    try:
        df = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise ValueError(f"{path}: empty file, expected the columns {', '.join(columns)}") from None
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"{path}: missing column {', '.join(repr(c) for c in missing)}")
    if df.empty:
        raise ValueError(f"{path}: no rows")
    return df


def _bool_column(df: pd.DataFrame, column: str, path: Path) -> pd.Series:
    if df[column].dtype == bool:
        return df[column]
    values = df[column].map(lambda v: BOOL_WORDS.get(str(v).strip().lower()))
    if values.isna().any():
        bad = df[column][values.isna()].iloc[0]
        raise ValueError(f"{path}: column {column!r} holds {bad!r}, expected true/false")
    return values.astype(bool)


def _int_column(df: pd.DataFrame, column: str, path: Path) -> pd.Series:
    values = pd.to_numeric(df[column], errors="coerce")
    if values.isna().any() or (values != values.round()).any():
        raise ValueError(f"{path}: column {column!r} must hold integers")
    return values.astype(int)


def _checked_episodes(path: Path) -> pd.DataFrame:
    df = read_checked_csv(path, EPISODE_COLUMNS)
    for column in ("seed", "bottle", "episode", "substeps_factor"):
        df[column] = _int_column(df, column, path)
    for column in ("success", "honest_success", "honest_success_v1"):
        df[column] = _bool_column(df, column, path)
    df["method"] = df["method"].astype(str)
    if not df["split"].isin(SPLITS).all():
        raise ValueError(f"{path}: column 'split' must be one of {SPLITS}")
    for column in ("honest_success", "honest_success_v1"):
        if (df[column] & ~df["success"]).any():
            raise ValueError(f"{path}: column {column!r} is true where 'success' is false")
    if (df["substeps_factor"] < 1).any():
        raise ValueError(f"{path}: column 'substeps_factor' must be >= 1")
    key = ["method", "seed", "split", "substeps_factor", "bottle", "episode"]
    if df.duplicated(key).any():
        raise ValueError(f"{path}: repeated episodes (same {', '.join(key)})")
    return df


def load_episodes(paths: Iterable[str | os.PathLike]) -> pd.DataFrame:
    """The per-episode evaluation CSVs, checked and concatenated (bool success columns, int ids).

    ValueError naming the file (and the column) for a missing column, a file without rows, a value of the
    wrong kind, an honest success that is no success, or a (method, seed) found in two files."""
    frames, owner = [], {}
    for path in map(Path, paths):
        df = _checked_episodes(path)
        for run in df[["method", "seed"]].drop_duplicates().itertuples(index=False):
            if run in owner:
                raise ValueError(f"{path}: method {run[0]} seed {run[1]} is also in {owner[run]}")
            owner[run] = path
        frames.append(df)
    if not frames:
        raise ValueError("no evaluation CSVs given")
    return pd.concat(frames, ignore_index=True)


def success_rates(episodes: pd.DataFrame, per_bottle: bool = False) -> pd.DataFrame:
    """Per (method, seed, split, substeps_factor[, bottle]): episodes, successes, honest_successes and
    success / honest_success in % of the episodes."""
    keys = ["method", "seed", "split", "substeps_factor", *(["bottle"] if per_bottle else [])]
    rates = (
        episodes.groupby(keys)
        .agg(
            episodes=("success", "size"),
            successes=("success", "sum"),
            honest_successes=("honest_success", "sum"),
        )
        .reset_index()
    )
    for metric in METRICS:
        rates[metric] = 100.0 * rates[HITS[metric]] / rates["episodes"]
    return rates


def round_half_up(value: float) -> int:
    """``value`` to the nearest integer, halves up (62.5 -> 63), unlike Python's round."""
    return math.floor(value + 0.5)


def format_rate(mean: float, std: float, seeds: int) -> str:
    """The paper's "63±4"; with one seed, where the std is undefined, "63 (1 seed)"."""
    if seeds == 1:
        return f"{round_half_up(mean)} (1 seed)"
    return f"{round_half_up(mean)}±{round_half_up(std)}"


def bootstrap_interval(
    episodes: Sequence[int], hits: Sequence[int], n_boot: int, seed: int
) -> tuple[float, float]:
    """95 % percentile bootstrap interval (%) of the mean rate over seeds and episodes (module docstring);
    ``episodes`` and ``hits`` per seed."""
    n, k = np.asarray(episodes), np.asarray(hits)
    rng = np.random.default_rng(seed)
    drawn = rng.integers(0, len(n), size=(n_boot, len(n)))
    resampled = rng.binomial(n[drawn], k[drawn] / n[drawn])
    replicates = 100.0 * (resampled / n[drawn]).mean(axis=1)
    low, high = np.percentile(replicates, [2.5, 97.5])
    return float(low), float(high)


def aggregate(rates: pd.DataFrame, n_boot: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Per (method, split, substeps_factor): seeds, episodes and, for honest success then success,
    ``<metric>_mean``, ``_std`` (ddof=1, NaN with one seed), ``_low``, ``_high`` (bootstrap, %) and
    ``_text`` ("63±4")."""
    if "bottle" in rates.columns:
        raise ValueError("aggregate takes per-seed rates (success_rates without per_bottle)")
    rows = []
    for (method, split, factor), group in rates.groupby(["method", "split", "substeps_factor"]):
        group = group.sort_values("seed")
        seeds = len(group)
        row = {"method": method, "split": split, "substeps_factor": factor, "seeds": seeds}
        row["episodes"] = int(group["episodes"].sum())
        for metric in METRICS:
            values = group[metric].to_numpy(float)
            mean, std = values.mean(), values.std(ddof=1) if seeds > 1 else float("nan")
            low, high = bootstrap_interval(group["episodes"], group[HITS[metric]], n_boot, seed)
            row |= {
                f"{metric}_mean": mean,
                f"{metric}_std": std,
                f"{metric}_low": low,
                f"{metric}_high": high,
            }
            row[f"{metric}_text"] = format_rate(mean, std, seeds)
        rows.append(row)
    return pd.DataFrame(rows)


def evaluation_files(eval_dir: str | os.PathLike, methods: Iterable[str]) -> dict[str, dict[int, Path]]:
    """{method: {seed: its evaluation CSV}} of every CSV under ``eval_dir/<method>/<seed>.csv``, whichever
    run wrote it: a partial rerun replaces its methods' files and leaves the others' in place."""
    found = {}
    for method in methods:
        csvs = [p for p in Path(eval_dir, method).glob("*.csv") if p.stem.isdigit()]
        found[method] = {int(p.stem): p for p in sorted(csvs, key=lambda p: int(p.stem))}
    return found


def run_labels(files: Mapping[str, Mapping[int, Path]]) -> dict[str, str]:
    """{method: "run <commit> <date>"} from the run records beside its evaluation CSVs (``<seed>.json``,
    ``vtao_lib.eval.protocol.run_record``); several runs are listed, a CSV without a record reads
    "run unknown"."""
    labels = {}
    for method, seeds in files.items():
        runs = []
        for csv_path in seeds.values():
            record_path = csv_path.with_suffix(".json")
            if record_path.exists():
                record = json.loads(record_path.read_text())
                runs.append(f"{record['commit'][:7]}{'+dirty' * record['commit'].endswith('+dirty')} "
                            f"{record['finished'][:10]}")  # fmt: skip
            else:
                runs.append("unknown")
        if runs:
            labels[method] = "run " + ", ".join(dict.fromkeys(runs))
    return labels


def progress_paths(
    rl_dir: str | os.PathLike, methods: Iterable[str], seeds: Iterable[int]
) -> dict[str, dict[int, list[Path]]]:
    """{method: {seed: its existing ``stage{1,2}/progress.csv``}} under ``rl_dir``; runs without any are
    left out, methods without runs map to {}."""
    found = {}
    for method in methods:
        runs = {}
        for seed in seeds:
            stages = [Path(rl_dir, method, str(seed), f"stage{s}", "progress.csv") for s in (1, 2)]
            if existing := [p for p in stages if p.exists()]:
                runs[seed] = existing
        found[method] = runs
    return found


def seed_curve(paths: Sequence[str | os.PathLike]) -> tuple[pd.DataFrame, int | None]:
    """One seed's training success and honest success (%) against the iteration of stage 1 then stage 2
    on one axis (stage 2's first iteration follows stage 1's last), and that switch (None: one stage)."""
    df = pd.concat([read_checked_csv(p, PROGRESS_COLUMNS) for p in paths], ignore_index=True)
    stage1, stage2 = df[df.stage == 1], df[df.stage == 2]
    switch = int(stage1.iteration.max()) if len(stage1) and len(stage2) else None
    shift = (switch or 0) - (stage2.iteration.min() - 1 if len(stage2) else 0)
    curve = pd.DataFrame({"x": np.where(df.stage == 2, df.iteration + shift, df.iteration)})
    for metric in METRICS:
        curve[metric] = 100.0 * df[metric].to_numpy(float)
    return curve.drop_duplicates("x", keep="last").sort_values("x"), switch
