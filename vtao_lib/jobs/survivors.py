"""``make unlock``'s check: exits 1 naming the live processes of workflow runs in this folder (the jobs
of a run whose Snakemake was killed, or a run still going), 0 when there are none.

    python -m vtao_lib.jobs.survivors
"""

from __future__ import annotations

import sys
from pathlib import Path

import psutil

from vtao_lib.jobs.processes import RUN, counted, describe, parse_marker, run_processes


def report(directory: Path) -> str | None:
    """Why ``directory`` must not be unlocked now, or None."""
    alive = run_processes(directory=directory)
    if not alive:
        return None
    runs = set()
    for proc in alive:
        try:
            runs.add(parse_marker(proc.environ()[RUN])[0])
        except (psutil.Error, KeyError):
            continue
    going = sorted(pid for pid in runs if psutil.pid_exists(pid))
    listed = "".join(f"\n    {describe(p)}" for p in alive)
    if going:  # Snakemake stops its jobs when stopped
        advice = f"the run is still going: let it finish or stop it (kill {' '.join(map(str, going))})"
    else:
        pids = " ".join(str(p.pid) for p in alive)
        advice = f"its snakemake has ended: wait for them or stop them (kill {pids})"
    return (
        f"not unlocking {directory}: {counted(len(alive))} of a workflow run in it alive:{listed}\n"
        f"{advice}, then unlock again"
    )


def main() -> None:
    reason = report(Path.cwd())
    if reason:
        sys.exit(reason)
    print(f"no process of a workflow run in {Path.cwd().resolve()} is alive")


if __name__ == "__main__":
    main()
