"""The line a workflow job prints on the console when it ends, read from its log: on success the log's
last line, on failure the error the log ends with (the exception line and what follows it, else the last
lines), so the console says what failed and not only which log to read. A failure also writes the job's
failure mark (``failure_mark``), so the next run reruns it, and says so.

    python -m vtao_lib.jobs.console ok LOG
    python -m vtao_lib.jobs.console failed LOG EXIT_STATUS
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from vtao_lib.jobs.failure_mark import write_mark

TAIL_BYTES = 64 * 1024  # the end of the log that is read
CONTEXT = 3  # lines shown after an exception line, or at the end of a log without one
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
# An exception's last line: "DatasetSchemaError: ...", "papermill.exceptions.X: ...", "KeyboardInterrupt".
EXCEPTION = re.compile(r"^(?:[A-Za-z_]\w*\.)*[A-Za-z_]\w*(?:Error|Exception|Exit|Interrupt)(?::.*)?$")


def log_lines(path: str | Path) -> list[str]:
    """The non-blank lines at the end of a log: bytes that are not UTF-8 replaced, colour codes removed,
    carriage returns (progress bars) taken as line ends."""
    with open(path, "rb") as f:
        f.seek(max(f.seek(0, 2) - TAIL_BYTES, 0))
        text = f.read().decode("utf-8", errors="replace")
    lines = (ANSI.sub("", line).rstrip() for line in re.split(r"\r\n|\r|\n", text))
    return [line for line in lines if line.strip()]


def error_lines(lines: list[str]) -> list[str]:
    """The last exception line and at most CONTEXT lines after it; the last CONTEXT lines if none."""
    for i in range(len(lines) - 1, -1, -1):
        if EXCEPTION.match(lines[i]):
            return lines[i : i + 1 + CONTEXT]
    return lines[-CONTEXT:]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("outcome", choices=("ok", "failed"))
    parser.add_argument("log", type=Path)
    parser.add_argument("status", nargs="?", default="?", help="the job's exit status (failed)")
    args = parser.parse_args(argv)
    lines = log_lines(args.log) if args.log.is_file() else []
    if args.outcome == "ok":
        print(f"[{args.log.stem}] {lines[-1] if lines else '(empty log)'}", flush=True)
        return
    shown = error_lines(lines) or ["(empty log)"]
    mark = write_mark(args.log, args.status)
    head = f"[{args.log.stem}] failed (exit {args.status}); {args.log} ends:"
    tail = (
        f"[{args.log.stem}] its previous outputs stay (Snakemake restores them); "
        f"the next run reruns it ({mark})"
    )
    print(head, *(f"    {line}" for line in shown), tail, sep="\n", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
