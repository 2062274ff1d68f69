"""A workflow run's processes: stopped with it (SIGTERM, kill -9), and ``make unlock`` refused while one
lives."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vtao_lib.jobs.processes import RUN, run_marker, run_processes
from vtao_lib.jobs.survivors import report

ROOT = Path(__file__).resolve().parents[1]
SLEEPER = [sys.executable, "-c", "import time; time.sleep(120)"]


def _marked(marker: str) -> subprocess.Popen:
    return subprocess.Popen(SLEEPER, env={**os.environ, RUN: marker})


def _ended_pid() -> int:
    """The pid of a process that has ended (a run's Snakemake that was killed)."""
    gone = subprocess.Popen(["true"])
    gone.wait()
    return gone.pid


def test_unlock_is_refused_while_a_job_of_the_run_lives(tmp_path):
    job = _marked(run_marker(_ended_pid(), tmp_path))
    elsewhere = _marked(run_marker(_ended_pid(), tmp_path / "other"))
    try:
        reason = report(tmp_path)
        assert reason is not None and f"\n    {job.pid}  {' '.join(SLEEPER)}" in reason
        assert f"snakemake has ended: wait for them or stop them (kill {job.pid})" in reason
        assert str(elsewhere.pid) not in reason
        if shutil.which("make"):  # make unlock: refused before snakemake --unlock runs
            run = subprocess.run(
                [
                    "make",
                    "-s",
                    "-f",
                    str(ROOT / "Makefile"),
                    "unlock",
                    "STAMP=",
                    f"BIN={Path(sys.executable).parent}",
                ],
                cwd=tmp_path,
                capture_output=True,
                text=True,
            )
            assert run.returncode != 0 and str(job.pid) in run.stderr and "Unlocked" not in run.stdout
    finally:
        for proc in (job, elsewhere):
            proc.kill()
            proc.wait()
    assert report(tmp_path) is None


def test_unlock_under_a_run_still_going_says_to_stop_the_run(tmp_path):
    job = _marked(run_marker(os.getpid(), tmp_path))  # this process stands for the live Snakemake
    try:
        reason = report(tmp_path)
        assert (
            reason is not None
            and f"the run is still going: let it finish or stop it (kill {os.getpid()})" in reason
        )
    finally:
        job.kill()
        job.wait()


# A stand-in for Snakemake: watches its run as the Snakefile's onstart does, starts one job, waits.
FAKE_WORKFLOW = f"""
import subprocess, sys
from vtao_lib.jobs.processes import watch_run
watch_run()
job = subprocess.Popen({SLEEPER!r})
print(job.pid, flush=True)
job.wait()
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _stopped(pid: int, within: float) -> bool:
    deadline = time.monotonic() + within
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return not _alive(pid)


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_stopping_the_workflow_stops_its_job(tmp_path, how):
    workflow = subprocess.Popen(
        [sys.executable, "-c", FAKE_WORKFLOW], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    job = int(workflow.stdout.readline())
    try:
        assert [p.pid for p in run_processes(directory=tmp_path)] != []  # the job and the watchdog
        workflow.send_signal(how)
        assert workflow.wait(timeout=10) == -how
        assert _stopped(job, within=10), f"job {job} outlived the workflow"
        deadline = time.monotonic() + 10  # the watchdog ends after it
        while run_processes(directory=tmp_path) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert run_processes(directory=tmp_path) == []
    finally:
        if _alive(job):
            os.kill(job, signal.SIGKILL)
    if how == signal.SIGKILL:  # the watchdog's own word on what it stopped
        assert f"stopping its 1 process left:\n    {job}  " in workflow.stderr.read().decode()
