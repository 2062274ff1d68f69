"""The Snakemake workflow: the DAG per profile, a smoke run end to end, and a rerun that does nothing."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]


def _snakemake(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("profile", ["default", "paper", "smoke"])
def test_dry_run_lists_the_task_job(tmp_path, profile):
    run = _snakemake("-n", "--cores", "1", "--configfile", str(ROOT / f"config/{profile}.yaml"), cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "task" in run.stdout + run.stderr
    assert f"results/notebooks/00_task_{profile}.ipynb" in run.stdout + run.stderr


def test_bad_config_fails_with_the_key_name(tmp_path):
    run = _snakemake("-n", "--cores", "1", "--config", "seed=-3", cwd=tmp_path)
    assert run.returncode != 0
    assert "'seed'" in run.stdout + run.stderr


def test_smoke_run_end_to_end_then_nothing_to_do(tmp_path):
    smoke = str(ROOT / "config/smoke.yaml")
    first = _snakemake("--cores", "2", "--configfile", smoke, cwd=tmp_path)
    assert first.returncode == 0, first.stderr[-3000:]
    for name in (
        "results/figures/bottles.png",
        "results/figures/scene.png",
        "results/notebooks/00_task_smoke.ipynb",
    ):
        assert (tmp_path / name).stat().st_size > 1000, name
    again = _snakemake("--cores", "2", "--configfile", smoke, cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "Nothing to be done" in again.stdout + again.stderr
