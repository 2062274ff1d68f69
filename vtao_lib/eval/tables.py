"""The paper's tables from the aggregated success rates (``vtao_lib.eval.stats.aggregate``).

:func:`main_table` (Fig. 4's methods) and :func:`ablation_table` (Table 2) lead with honest success, then the
paper's success beside the paper's value where the text gives one. A cell reads "mean±std [low–high]". A
method without data reads "not run"; one that stands in for another (``aliases``, e.g. v1 trained as VTA)
says so in its "Data" column.

Provenance. :func:`write_table` writes ``<stem>.csv`` (the cells), ``<stem>.md`` (title, caption, table
and a footer naming the commit and the sidecar) and ``<stem>.json`` (table name, columns, caption and the
caller's provenance dict: ``vtao_lib.provenance.provenance(cfg, created_by)`` = config YAML, commit,
created_by, plus whatever the caller adds, e.g. "inputs").
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import pandas as pd

from vtao_lib.atomic import write_atomic
from vtao_lib.eval.stats import NORMAL_PHYSICS, round_half_up
from vtao_lib.experiments import TABLE1_METHODS, TABLE2_METHODS, get_variant, table2_row

NOT_RUN, NOT_GIVEN = "not run", "not given"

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
