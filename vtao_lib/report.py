"""The evaluation's aggregation and the report: the paper's tables and figures from the workflow's CSVs.

Inputs, written by the RL rules:

* per-episode evaluation CSVs, ``results/<profile>/eval/{method}/{seed}.csv``, with :data:`EPISODE_COLUMNS`
  (``success``: cap turned more than 4 rad, the paper's definition; ``honest_success``: a success whose
  rotation is >= 80 % explained by touching hand points, penetration < 5 mm, contact force < 20 N;
  ``substeps_factor`` 1 is normal physics, the robustness check doubles the substeps);
* per-iteration training CSVs, ``{rl_dir}/{method}/{seed}/stage{1,2}/progress.csv``, with at least
  :data:`PROGRESS_COLUMNS` (success and honest success: fractions, moving averages over the last ten
  episodes across envs, the paper's training success; NaN before the first episode ends).

Statistics. :func:`success_rates` gives each (method, seed, split, substeps_factor) its success and
honest success in % of its episodes. :func:`aggregate` gives each (method, split, substeps_factor) the mean
and the sample standard deviation (ddof=1) of the per-seed rates, written like the paper ("63±4", rounded
half up to integers; one seed: "63 (1 seed)"), and a 95 % percentile bootstrap interval of the mean over
seeds and episodes. The bootstrap, for each (method, split, substeps_factor) and each metric with a fresh
``numpy.random.default_rng(seed)``, S seeds in seed order, seed s with n_s episodes of which k_s count:
``drawn = rng.integers(0, S, size=(n_boot, S))`` resamples the seeds with replacement; then each drawn
seed's n_s episodes are resampled with replacement, whose number of successes is Binomial(n_s, k_s/n_s),
drawn by one ``rng.binomial(n[drawn], k[drawn] / n[drawn])`` (C order); a replicate is the mean over its S
drawn seeds of successes / n_s, in %; the interval is ``np.percentile(replicates, [2.5, 97.5])``.

Tables (:func:`main_table`: Fig. 4's methods; :func:`ablation_table`: Table 2) lead with honest success,
then the paper's success beside the paper's value where the text gives one. A cell reads "mean±std
[low–high]". A method without data reads "not run"; one that stands in for another (``aliases``, e.g. v1
trained as VTA) says so in its "Data" column.

Provenance. :func:`write_table` writes ``<stem>.csv`` (the cells), ``<stem>.md`` (title, caption, table
and a footer naming the commit and the sidecar) and ``<stem>.json`` (table name, columns, caption and the
caller's provenance dict: ``vtao_lib.provenance.provenance(cfg, created_by)`` = config YAML, commit,
created_by, plus whatever the caller adds, e.g. "inputs"). Every figure is a deterministic PNG with two
text chunks, "Title" and "Description" = the provenance dict as JSON (sorted keys, ASCII) and no
"Software" chunk; :func:`png_provenance` reads it back.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from PIL import Image

from vtao_lib.atomic import write_atomic
from vtao_lib.experiments import TABLE1_METHODS, TABLE2_METHODS, get_variant, table2_row
from vtao_lib.figures import DPI, new_figure

EPISODE_COLUMNS = (
    "method", "seed", "bottle", "split", "episode", "substeps_factor", "cap_angle", "explained_fraction",
    "max_penetration", "max_contact_force", "success", "honest_success",
)  # fmt: skip
PROGRESS_COLUMNS = (
    "stage", "iteration", "timesteps", "episodes", "success", "honest_success", "cap_angle",
    "explained_fraction", "max_penetration", "max_contact_force", "steps_per_s",
)  # fmt: skip
SPLITS = ("seen", "unseen")
METRICS = ("honest_success", "success")  # tables and figures lead with honest success
HITS = {"honest_success": "honest_successes", "success": "successes"}
NORMAL_PHYSICS = 1
NOT_RUN, NOT_GIVEN = "not run", "not given"
BOOL_WORDS = {"true": True, "false": False, "1": True, "0": False, "1.0": True, "0.0": False}
ABLATION_PANELS = (
    ("Bimanual pre-training", ("v1", "v2", "v3", "v4", "VTAO")),
    ("Action prediction horizon", ("v1", "v5", "v6")),
    ("Number of action tokens", ("v1", "v7", "v8")),
)
"""Fig. 5's panels: title and methods (v1, the reference, first so that it keeps its colour)."""
TABLE2_NAMES = {"VTAO": "Ours (VTAO)"}
MAIN_CAPTION = (
    "Success rates (%) of the Fig. 4 methods, mean±std over seeds [95 % bootstrap interval over seeds "
    "and episodes]. Honest: cap turned > 4 rad with >= 80 % of the rotation explained by hand contacts, "
    "penetration < 5 mm, contact force < 20 N. Seen/Unseen: the paper's success (cap turned > 4 rad), "
    "beside the paper's value where its text gives one (Fig. 4's values are not in the text). The "
    "robustness column repeats the seen evaluation with the physics substeps multiplied."
)
ABLATION_CAPTION = (
    "Table 2: success rates (%) of the ablations, mean±std over seeds [95 % bootstrap interval]; "
    "honest success first, then the paper's success (cap turned > 4 rad) beside the paper's values."
)
TRAINING_PX = (1200, 600)
ABLATION_PX = (1500, 520)
BARS_PX = (1200, 560)
HEATMAP_COLUMN_PX, HEATMAP_ROW_PX = 62, 34
MONTAGE_TILE_PX = (600, 480)
TAB10 = matplotlib.colormaps["tab10"].colors


# ----- reading and checking CSVs ------------------------------------------------------------------------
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
    for column in ("success", "honest_success"):
        df[column] = _bool_column(df, column, path)
    df["method"] = df["method"].astype(str)
    if not df["split"].isin(SPLITS).all():
        raise ValueError(f"{path}: column 'split' must be one of {SPLITS}")
    if (df["honest_success"] & ~df["success"]).any():
        raise ValueError(f"{path}: column 'honest_success' is true where 'success' is false")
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


# ----- statistics ---------------------------------------------------------------------------------------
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


def data_sources(
    methods: Iterable[str], available: Iterable[str], aliases: Mapping[str, str] | None = None
) -> dict[str, str | None]:
    """For each method, the method whose runs stand for it: itself when it has data, else its alias
    (``aliases``, e.g. {"v1": "VTA"}) when that has data, else None (not run)."""
    available, aliases = set(available), dict(aliases or {})

    def source(method: str) -> str | None:
        if method in available:
            return method
        return aliases.get(method) if aliases.get(method) in available else None

    return {method: source(method) for method in methods}


# ----- tables -------------------------------------------------------------------------------------------
def _cell(aggregated: pd.DataFrame, method: str | None, split: str, factor: int, metric: str) -> str:
    """The cell "mean±std [low–high]" of one aggregated row; "not run" without one."""
    if method is None:
        return NOT_RUN
    row = aggregated[
        (aggregated.method == method) & (aggregated.split == split) & (aggregated.substeps_factor == factor)
    ]
    if row.empty:
        return NOT_RUN
    row = row.iloc[0]
    low, high = round_half_up(row[f"{metric}_low"]), round_half_up(row[f"{metric}_high"])
    return f"{row[f'{metric}_text']} [{low}–{high}]"


def _data_note(
    aggregated: pd.DataFrame, method: str, source: str | None, runs: Mapping[str, str] | None = None
) -> str:
    if source is None:
        return NOT_RUN
    seeds = int(aggregated.loc[aggregated.method == source, "seeds"].max())
    note = f"{seeds} seed{'s' if seeds > 1 else ''}"
    if runs and runs.get(source):
        note += f", {runs[source]}"
    return note if source == method else f"{source}'s runs ({method} = {source}), {note}"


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
    ``vtao_lib.evaluate.run_record``); several runs are listed, a CSV without a record reads "run unknown"."""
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


def _result_columns(aggregated: pd.DataFrame, method: str, source: str | None) -> dict[str, str]:
    """Honest seen/unseen, then the paper's success beside the paper's values."""
    variant = get_variant(method)
    return {
        "Honest seen": _cell(aggregated, source, "seen", NORMAL_PHYSICS, "honest_success"),
        "Honest unseen": _cell(aggregated, source, "unseen", NORMAL_PHYSICS, "honest_success"),
        "Seen": _cell(aggregated, source, "seen", NORMAL_PHYSICS, "success"),
        "Paper seen": variant.paper_seen or NOT_GIVEN,
        "Unseen": _cell(aggregated, source, "unseen", NORMAL_PHYSICS, "success"),
        "Paper unseen": variant.paper_unseen or NOT_GIVEN,
    }


def robustness_column(factor: int) -> str:
    """The main table's column of the evaluation with the substeps multiplied by ``factor``."""
    return f"Honest seen, substeps x{factor}"


def main_table(
    aggregated: pd.DataFrame,
    aliases: Mapping[str, str] | None = None,
    robustness_factor: int = 2,
    methods: Sequence[str] = TABLE1_METHODS,
    runs: Mapping[str, str] | None = None,
) -> pd.DataFrame:
    """Fig. 4's methods in Table 1's order: Method, Honest seen, Honest unseen, Seen, Paper seen, Unseen,
    Paper unseen, the robustness column (honest success on seen bottles with the substeps multiplied by
    ``robustness_factor``) and Data (seeds, the alias used, the run of ``runs`` (``run_labels``), or
    "not run")."""
    sources = data_sources(methods, aggregated.method, aliases)
    rows = []
    for method, source in sources.items():
        row = {"Method": method, **_result_columns(aggregated, method, source)}
        row[robustness_column(robustness_factor)] = _cell(
            aggregated, source, "seen", robustness_factor, "honest_success"
        )
        rows.append({**row, "Data": _data_note(aggregated, method, source, runs)})
    return pd.DataFrame(rows)


def ablation_table(
    aggregated: pd.DataFrame, aliases: Mapping[str, str] | None = None, runs: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """Table 2: Method (VTAO as "Ours (VTAO)"), Tac, Act, PredictAct, ActToken, Obj, then the result
    columns of :func:`main_table` (ours beside the paper's) and Data."""
    sources = data_sources(TABLE2_METHODS, aggregated.method, aliases)
    rows = []
    for method, source in sources.items():
        row = {"Method": TABLE2_NAMES.get(method, method), **table2_row(get_variant(method))}
        row |= _result_columns(aggregated, method, source)
        rows.append({**row, "Data": _data_note(aggregated, method, source, runs)})
    return pd.DataFrame(rows)


def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub pipe table of ``df``'s cells."""

    def line(cells: Iterable) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    rows = [line(df.columns), line("---" for _ in df.columns)]
    return "\n".join(rows + [line(row) for row in df.itertuples(index=False)])


def _footer(provenance: Mapping, sidecar: str) -> str:
    return (
        f"Made by {provenance['created_by']} at commit `{provenance['commit']}`; configuration and inputs "
        f"in `{sidecar}`."
    )


def _write_text(path: Path, text: str) -> Path:
    return write_atomic(path, lambda f: f.write(text.encode("utf-8")))


def write_table(
    df: pd.DataFrame, stem: str | os.PathLike, provenance: Mapping, title: str, caption: str = ""
) -> list[Path]:
    """``<stem>.csv``, ``<stem>.md`` (title, caption, table, provenance footer) and the ``<stem>.json``
    sidecar ({"table", "columns", "caption", **provenance}); returns the three paths."""
    stem = Path(stem)
    sidecar = stem.with_suffix(".json")
    md = f"# {title}\n\n{caption}\n\n{markdown_table(df)}\n\n{_footer(provenance, sidecar.name)}\n"
    meta = {"table": stem.name, "columns": list(df.columns), "caption": caption, **provenance}
    return [
        _write_text(stem.with_suffix(".csv"), df.to_csv(index=False, lineterminator="\n")),
        _write_text(stem.with_suffix(".md"), md),
        _write_text(sidecar, json.dumps(meta, indent=2, sort_keys=True, ensure_ascii=False) + "\n"),
    ]


def readme_main_table(
    main: pd.DataFrame, provenance: Mapping, table_path: str = "results/default/tables/main.md"
) -> str:
    """The README's results section body: caption, the main table and where it came from."""
    return f"{MAIN_CAPTION}\n\n{markdown_table(main)}\n\n{_footer(provenance, table_path)}\n"


# ----- figures ------------------------------------------------------------------------------------------
def save_figure(fig: Figure, path: str | os.PathLike, title: str, provenance: Mapping) -> Path:
    """Write ``fig`` as a PNG atomically with the text chunks Title and Description (the provenance as
    sorted ASCII JSON) and no Software chunk, so equal figures and provenance give equal bytes."""
    metadata = {"Software": None, "Title": title, "Description": json.dumps(provenance, sort_keys=True)}
    return write_atomic(Path(path), lambda f: fig.savefig(f, format="png", dpi=DPI, metadata=metadata))


def png_provenance(path: str | os.PathLike) -> dict:
    """The provenance dict a :func:`save_figure` PNG carries."""
    with Image.open(path) as image:
        return json.loads(image.text["Description"])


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
    return save_figure(fig, path, "training success per iteration (Fig. 4 left)", provenance)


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
    return save_figure(fig, path, "training success of the ablations (Fig. 5)", provenance)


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
    return save_figure(fig, path, "evaluation success per method (Fig. 4 right)", provenance)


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
    return save_figure(fig, path, "honest success per method and bottle", provenance)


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
    return save_figure(fig, path, "pre-training figures: " + ", ".join(figure_paths), provenance)
