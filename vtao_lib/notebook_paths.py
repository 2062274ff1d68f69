"""The notebooks' paths, whether papermill runs them in the workflow or a researcher opens one to explore.

The workflow passes every path (relative to the folder Snakemake runs in). Opened on its own, a notebook
takes its defaults: the smoke profile's files (``make smoke`` writes them) and outputs under ``explore/``
beside the notebook (Jupyter runs it in ``notebooks/``). An input path that does not exist where the
notebook runs is looked up from the repository's root (where ``make smoke`` writes); one found nowhere
stops the notebook with the parameter's name and how to get the file. No output goes into the committed
record ``results/``: ``make record`` alone writes there.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]  # the repository's root
RECORD = ROOT / "results"


def input_path(name: str, value: str) -> str:
    """The path of the input parameter ``name`` (given ``value``): as given when it exists, else from the
    repository's root; FileNotFoundError naming the parameter when neither exists."""
    given = Path(value)
    for candidate in (given, ROOT / given):
        if candidate.exists():
            return str(candidate)
    raise FileNotFoundError(
        f"parameter {name} = {value!r}: no such file or folder here ({Path.cwd()}) or under {ROOT}. Its "
        f"default is the smoke profile's: run `make smoke` first, or pass a path (papermill: -p {name} PATH)"
    )


def output_dir(name: str, value: str) -> str:
    """The output folder of parameter ``name``, created; ValueError when it lies in the committed record."""
    folder = Path(value).resolve()
    if folder == RECORD or RECORD in folder.parents:
        raise ValueError(
            f"parameter {name} = {value!r} is inside the committed record {RECORD}: a notebook writes beside "
            "itself (explore/) or where a parameter says; `make record` promotes a workflow run to the record"
        )
    folder.mkdir(parents=True, exist_ok=True)
    return value
