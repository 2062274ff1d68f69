"""A failed job's mark, which makes the next run rerun it.

The workflow flags every output ``update``, so Snakemake neither deletes a job's outputs before it runs
nor after it fails: it restores the previous good ones (``Restored previous version of ...``), which then
look done to the next run. The mark, ``logs/failed/<the job's log name>``, says when the job last failed;
every rule reads it as a param, so a new failure changes the param and the next run reruns the job
("Params have changed ...: ... now: 'failed at ...'"). A mark is never removed: a success records it as
the param it ran with.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from vtao_lib.atomic import write_atomic


def mark_path(log: str | os.PathLike) -> Path:
    """Where the failure mark of the job logging to ``log`` is kept."""
    log = Path(log)
    return log.parent / "failed" / log.name


def read_mark(log: str | os.PathLike) -> str:
    """The job's failure mark ("" for a job that never failed)."""
    path = mark_path(log)
    return path.read_text().strip() if path.is_file() else ""


def write_mark(log: str | os.PathLike, status: str) -> Path:
    """Mark the job as failed now with exit ``status``; the mark's path."""
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    text = f"failed at {stamp} (exit {status}, pid {os.getpid()})\n"
    return write_atomic(mark_path(log), lambda f: f.write(text), binary=False)
