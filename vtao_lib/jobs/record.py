"""``make record``: a finished workflow run (``out/<profile>/``) becomes the committed record
(``results/<profile>/``), which git then holds; the record is replaced whole, in one rename, and only by a
run whose report and comparison with the record exist (an unfinished run would leave a record of half a run).

    python -m vtao_lib.jobs.record out/default results/default
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from vtao_lib.atomic import replacing_folder

FINISHED = ("tables/main.md", "tables/ablation.md", "tables/record_diff.md")  # what a finished run wrote last


def record(run: Path, destination: Path) -> list[str]:
    """Copy ``run`` onto ``destination`` (replacing it whole); the files copied, relative to it. ValueError
    naming what an unfinished run lacks."""
    missing = [name for name in FINISHED if not (run / name).is_file()]
    if missing:
        raise ValueError(
            f"{run} is not a finished workflow run (missing {', '.join(missing)}): run the workflow to "
            "the end first (make reproduce, or make smoke)"
        )
    with replacing_folder(destination) as tmp:
        shutil.copytree(run, tmp, dirs_exist_ok=True)
    return sorted(str(p.relative_to(destination)) for p in destination.rglob("*") if p.is_file())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the run's folder, out/<profile>")
    parser.add_argument("destination", type=Path, help="the record's folder, results/<profile>")
    args = parser.parse_args(argv)
    try:
        files = record(args.run, args.destination)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    print(f"{args.destination}: {len(files)} files from {args.run}; commit them: git add {args.destination}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
