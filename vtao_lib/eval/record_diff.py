"""How a run's evaluation compares with the committed record, method by method.

A workflow run writes its own results (``out/<profile>/``); the committed ``results/<profile>/`` is the
record of an earlier run, never its cache. At the end of a run this reads both folders' per-episode CSVs
(``<eval>/{method}/{seed}.csv``, ``stats.EPISODE_COLUMNS``) and gives, per method and split at normal
physics (``substeps_factor`` 1), the run's and the record's honest (gate v2) and raw success rates in % of
the episodes of every seed, the mean cap angle, the number of episodes, and how many of the episodes both
hold (same seed, bottle, split and episode) changed their honest verdict. ``make record`` promotes a run
to the record.

    python -m vtao_lib.eval.record_diff RUN_EVAL RECORD_EVAL [--out FILE.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from vtao_lib.atomic import write_atomic

KEY = ["seed", "bottle", "split", "episode"]  # one episode of a method
STATUSES = ("differs", "same rates", "only in the run", "only in the record")
COLUMNS = [
    "method", "split", "episodes (run / record)", "honest % (run / record)", "raw % (run / record)",
    "cap rad (run / record)", "verdicts changed", "status",
]  # fmt: skip


def read_episodes(eval_dir: Path) -> pd.DataFrame:
    """Every method's episodes at normal physics under ``eval_dir`` (empty when the folder is missing)."""
    frames = [pd.read_csv(path) for path in sorted(Path(eval_dir).glob("*/*.csv"))]
    if not frames:
        names = ["method", *KEY, "substeps_factor", "cap_angle", "success", "honest_success"]
        return pd.DataFrame(columns=names)
    episodes = pd.concat(frames, ignore_index=True)
    return episodes[episodes["substeps_factor"] == 1]


def judged_by_gate_v2(eval_dir: Path) -> bool:
    """Whether every CSV under ``eval_dir`` was written under gate v2 (it names the checks that failed)."""
    return all("gate_failures" in pd.read_csv(p, nrows=0).columns for p in Path(eval_dir).glob("*/*.csv"))


def _rates(episodes: pd.DataFrame) -> tuple[int, float, float, float]:
    """(episodes, honest %, raw %, mean cap angle) of one method's split."""
    n = len(episodes)
    if n == 0:
        return 0, float("nan"), float("nan"), float("nan")
    return (
        n,
        100.0 * episodes["honest_success"].mean(),
        100.0 * episodes["success"].mean(),
        float(episodes["cap_angle"].mean()),
    )


def compare(run: pd.DataFrame, record: pd.DataFrame) -> pd.DataFrame:
    """One row per (method, split) of either: the two sides' rates and what changed (``COLUMNS``)."""
    rows = []
    keys = ["method", "split"]
    pairs = sorted(set(map(tuple, run[keys].values)) | set(map(tuple, record[keys].values)))
    for method, split in pairs:
        mine = run[(run["method"] == method) & (run["split"] == split)]
        theirs = record[(record["method"] == method) & (record["split"] == split)]
        (n_run, honest_run, raw_run, cap_run), (n_rec, honest_rec, raw_rec, cap_rec) = (
            _rates(mine),
            _rates(theirs),
        )
        both = mine.merge(theirs, on=KEY, suffixes=("_run", "_record"))
        changed = int((both["honest_success_run"] != both["honest_success_record"]).sum())
        if not n_rec:
            status = "only in the run"
        elif not n_run:
            status = "only in the record"
        elif changed or (honest_run, raw_run) != (honest_rec, raw_rec) or len(both) != n_run:
            status = "differs"
        else:
            status = "same rates"
        rows.append(
            [
                method,
                split,
                f"{n_run} / {n_rec}",
                f"{_pct(honest_run)} / {_pct(honest_rec)}",
                f"{_pct(raw_run)} / {_pct(raw_rec)}",
                f"{_num(cap_run)} / {_num(cap_rec)}",
                f"{changed} of {len(both)}",
                status,
            ]
        )
    return pd.DataFrame(rows, columns=COLUMNS)


def _pct(value: float) -> str:
    return "-" if value != value else f"{value:.0f}"


def _num(value: float) -> str:
    return "-" if value != value else f"{value:.2f}"


def markdown(table: pd.DataFrame, run_dir: Path, record_dir: Path) -> str:
    """The comparison as a markdown table with a heading naming both folders."""
    head = f"Run `{run_dir}` against the committed record `{record_dir}` (gate v2, normal physics)\n\n"
    if table.empty:
        return head + "Neither folder holds an evaluation.\n"
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + " --- |" * len(COLUMNS)]
    lines += ["| " + " | ".join(map(str, row)) + " |" for row in table.itertuples(index=False)]
    counts = table["status"].value_counts()
    summary = ", ".join(f"{counts[s]} {s}" for s in STATUSES if s in counts)
    return head + "\n".join(lines) + f"\n\n{summary}.\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the run's eval folder (out/<profile>/eval)")
    parser.add_argument("record", type=Path, help="the record's eval folder (results/<profile>/eval)")
    parser.add_argument("--out", type=Path, help="write the markdown here too")
    args = parser.parse_args(argv)
    if not args.run.is_dir():
        raise SystemExit(f"{args.run}: the run's eval folder does not exist (run the workflow first)")
    text = markdown(compare(read_episodes(args.run), read_episodes(args.record)), args.run, args.record)
    if not args.record.is_dir():
        text += f"\nNo committed record at {args.record}: nothing to compare with.\n"
    elif not judged_by_gate_v2(args.record):
        text += "\nThe record predates gate v2: its honest column is gate v1's verdict.\n"
    if args.out:
        write_atomic(args.out, lambda f: f.write(text), binary=False)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
