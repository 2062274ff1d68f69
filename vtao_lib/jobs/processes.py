"""Which processes belong to a workflow run, and stopping them.

The workflow marks its run in the environment its jobs inherit: ``VTAO_WORKFLOW_RUN`` is the Snakemake
process's id and the working directory. Every process of a job carries it (the papermill kernel, which
runs in a session of its own, and data-loader workers included), so the run's processes are found by
their environment, also after Snakemake itself is gone and they have been handed to init.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil

RUN = "VTAO_WORKFLOW_RUN"
GRACE_S = 5.0  # between SIGTERM and SIGKILL


def run_marker(pid: int, directory: str | os.PathLike) -> str:
    return f"{pid} {Path(directory).resolve()}"


def parse_marker(marker: str) -> tuple[int, Path]:
    """(Snakemake's pid, the working directory) of a ``VTAO_WORKFLOW_RUN`` value."""
    pid, directory = marker.split(" ", 1)
    return int(pid), Path(directory)


def run_processes(
    marker: str | None = None, directory: str | os.PathLike | None = None
) -> list[psutil.Process]:
    """The live processes (this one left out) marked as the run ``marker``, or as any run in ``directory``."""
    if (marker is None) == (directory is None):
        raise ValueError("run_processes: give marker or directory, not both")
    where = None if directory is None else Path(directory).resolve()
    found = []
    for proc in psutil.process_iter():
        if proc.pid == os.getpid():
            continue
        try:
            value = proc.environ().get(RUN)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
        if value is not None and (value == marker or (where is not None and parse_marker(value)[1] == where)):
            found.append(proc)
    return found


def counted(n: int) -> str:
    """The count and its noun: 1 process, 3 processes."""
    return f"{n} process" + ("" if n == 1 else "es")


def describe(proc: psutil.Process) -> str:
    """``pid  command line`` (cut at 160 characters)."""
    try:
        command = " ".join(proc.cmdline()) or proc.name()
    except psutil.Error:
        command = "(ended)"
    return f"{proc.pid}  {command[:160]}"


def _alive(proc: psutil.Process) -> bool:
    try:
        return proc.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _wait(processes: list[psutil.Process], timeout: float) -> list[psutil.Process]:
    """Those of ``processes`` still alive after at most ``timeout`` s. Polls rather than waits: a wait
    would reap Snakemake's own children, whose exit status Snakemake reads."""
    deadline = time.monotonic() + timeout
    alive = [p for p in processes if _alive(p)]
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [p for p in alive if _alive(p)]
    return alive


def stop(processes: list[psutil.Process], grace: float = GRACE_S) -> list[psutil.Process]:
    """SIGTERM to each, SIGKILL to those still alive ``grace`` seconds later; those that needed SIGKILL."""
    for proc in processes:
        try:
            proc.terminate()
        except psutil.NoSuchProcess:
            pass
    alive = _wait(processes, grace)
    for proc in alive:
        try:
            proc.kill()
        except psutil.NoSuchProcess:
            pass
    _wait(alive, grace)
    return alive


def watch_run() -> None:
    """Called once in the Snakemake process before its first job: marks the run for the jobs, starts the
    watchdog (``vtao_lib.jobs.watchdog``) that stops them when this process ends in any way, kill -9
    included, and makes SIGTERM and SIGINT stop them at once (Snakemake alone lets running jobs finish)."""
    marker = run_marker(os.getpid(), Path.cwd())
    os.environ[RUN] = marker
    watchdog = subprocess.Popen(
        [sys.executable, "-m", "vtao_lib.jobs.watchdog", str(os.getpid()), marker],
        stdin=subprocess.DEVNULL,
        start_new_session=True,  # outside the terminal's process group: a Ctrl-C leaves it to clean up
    )
    previous = {signum: signal.getsignal(signum) for signum in (signal.SIGTERM, signal.SIGINT)}

    def stop_jobs_first(signum, frame):
        """The run's processes (the watchdog left to end by itself) stopped, then the handler before."""
        stop([p for p in run_processes(marker) if p.pid != watchdog.pid])
        before = previous[signum]
        if callable(before):  # Snakemake's SIGTERM handler, Python's KeyboardInterrupt
            before(signum, frame)
        elif before == signal.SIG_DFL:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)

    for signum in previous:
        signal.signal(signum, stop_jobs_first)
