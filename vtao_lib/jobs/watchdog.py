"""The watchdog of one workflow run: waits for the Snakemake process to end (normally, by a signal, by
kill -9), then stops the processes still marked as the run's (``processes.run_processes``) and ends.

    python -m vtao_lib.jobs.watchdog SNAKEMAKE_PID MARKER
"""

from __future__ import annotations

import os
import select
import sys
import time

import psutil

from vtao_lib.jobs.processes import counted, describe, run_processes, stop

POLL_S = 1.0  # where pidfd_open is missing (not Linux)


def wait_for_exit(pid: int) -> None:
    """Returns once process ``pid`` has ended (at once if it is gone already)."""
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:
        return
    except (AttributeError, OSError):
        while psutil.pid_exists(pid):
            time.sleep(POLL_S)
        return
    try:
        select.select([fd], [], [])
    finally:
        os.close(fd)


def main(argv: list[str] | None = None) -> None:
    pid, marker = (sys.argv[1:] if argv is None else argv)[:2]
    wait_for_exit(int(pid))
    left = run_processes(marker)
    if left:
        names = "".join(f"\n    {describe(p)}" for p in left)
        print(
            f"watchdog: snakemake (pid {pid}) ended; stopping its {counted(len(left))} left:{names}",
            file=sys.stderr,
        )
        stop(left)


if __name__ == "__main__":
    main()
