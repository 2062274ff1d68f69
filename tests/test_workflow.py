"""The Snakemake workflow: the DAG per profile, a smoke run end to end, and a rerun that does nothing."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile")]
ALL_ENCODERS = 13  # V, T, A, VT, VTA, VTO, VTAO, v2, v4, v5, v6, v7, v8 (v1 and v3 reuse VTA and VT)
ALL_RL_METHODS = ALL_ENCODERS + 3  # and VTA-Scr, Base, Base+Obj; v1 and v3 reuse VTA's and VT's runs


def _snakemake(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([*SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True, timeout=900)


def _job_counts(output: str) -> dict[str, int]:
    """The "Job stats" table of a dry run: rule -> number of jobs."""
    table = output.split("Job stats:")[1].split("total")[0]
    return {rule: int(n) for rule, n in re.findall(r"^(\w[\w+-]*)\s+(\d+)$", table, flags=re.M)}


@pytest.mark.parametrize(
    ("profile", "shards", "encoders", "runs"),
    [
        ("default", 4, ALL_ENCODERS, ALL_RL_METHODS),  # 1 seed
        ("paper", 24, ALL_ENCODERS, 3 * ALL_RL_METHODS),  # 3 seeds
        ("smoke", 2, 1, 2),  # VTAO and Base
    ],
)
def test_dry_run_lists_the_jobs_of_each_stage(tmp_path, profile, shards, encoders, runs):
    run = _snakemake("-n", "--cores", "1", "--configfile", str(ROOT / f"config/{profile}.yaml"), cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    jobs = _job_counts(run.stdout + run.stderr)
    assert jobs["task"] == 1 and jobs["dataset"] == 1 and jobs["dataset_report"] == 1
    assert jobs["capture"] == shards and jobs["process"] == shards
    assert jobs["pretrain"] == encoders
    assert sum(n for rule, n in jobs.items() if rule.startswith("pretrain_report_")) == encoders
    for rule in ("rl_stage1", "rl_stage2", "rl_report", "evaluate"):
        assert jobs[rule] == runs, rule
    assert jobs["report"] == 1


def test_the_slurm_profile_dry_run_lists_the_paper_jobs(tmp_path):
    profile, paper = str(ROOT / "profiles/slurm"), str(ROOT / "config/paper.yaml")
    run = _snakemake("--profile", profile, "--configfile", paper, "--dry-run", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    jobs = _job_counts(run.stdout + run.stderr)
    assert jobs["pretrain"] == ALL_ENCODERS and jobs["rl_stage2"] == 3 * ALL_RL_METHODS


def test_one_ablation_is_rerun_through_the_config(tmp_path):
    run = _snakemake("-n", "--cores", "1", "--config", "variants=[VTAO,v5]", "seeds=[0]", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    jobs = _job_counts(run.stdout + run.stderr)
    assert jobs["pretrain"] == 2 and {"pretrain_report_VTAO", "pretrain_report_v5"} <= set(jobs)
    assert jobs["rl_stage1"] == 2 and jobs["evaluate"] == 2


def test_inherit_is_followed_under_snakemake_and_a_dry_run_writes_nothing(tmp_path):
    profile = tmp_path / "mine.yaml"
    profile.write_text(f"inherit: {ROOT / 'config' / 'long.yaml'}\nname: mine\n")
    args = ("-n", "--cores", "1", "--configfile", str(profile), "--config", "seeds=[0]")
    run = _snakemake(*args, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    jobs = _job_counts(run.stdout + run.stderr)
    assert jobs["capture"] == 16  # long.yaml's shards (default.yaml has 4), with --config on top: 1 seed
    assert jobs["rl_stage1"] == ALL_RL_METHODS
    assert "artifacts/mine/" in run.stdout and not (tmp_path / "artifacts").exists()


def test_bad_config_fails_with_the_key_name(tmp_path):
    run = _snakemake("-n", "--cores", "1", "--config", "seed=-3", cwd=tmp_path)
    assert run.returncode != 0
    assert "'seed'" in run.stdout + run.stderr
    run = _snakemake("-n", "--cores", "1", "--config", "variants=[VTAO,v9]", cwd=tmp_path)
    assert run.returncode != 0
    assert "'variants'" in run.stdout + run.stderr and "'v9'" in run.stdout + run.stderr


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
@pytest.mark.parametrize(("config", "folder"), [(None, "default"), ("config/smoke.yaml", "smoke")])
def test_make_times_writes_into_the_profile_folder(config, folder):
    extra = [] if config is None else [f"CONFIG={config}"]
    command = ["make", "--no-print-directory", "-n", "times", "STAMP=", *extra]  # also under `make test`
    run = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    assert run.stdout.splitlines() == [
        f".venv/bin/python benchmarks/workflow_summary.py --profile {folder} "
        f"--out out/{folder}/workflow_times.json"
    ]


@pytest.mark.slow
def test_smoke_run_end_to_end_then_nothing_to_do(tmp_path):
    smoke = str(ROOT / "config/smoke.yaml")
    first = _snakemake("--cores", "2", "--configfile", smoke, cwd=tmp_path)
    assert first.returncode == 0, first.stderr[-3000:]
    for name in (
        "out/smoke/figures/bottles.png",
        "out/smoke/figures/scene.png",
        "out/smoke/notebooks/00_task_smoke.ipynb",
        "out/smoke/notebooks/01_dataset_smoke.ipynb",
        "out/smoke/figures/dataset_frames.png",
        "artifacts/smoke/dataset/vtao.h5",
        "artifacts/smoke/pretrain/VTAO/encoder.pt",
        "out/smoke/figures/pretrain_VTAO_image.png",
        "out/smoke/notebooks/02_pretrain_VTAO_smoke.ipynb",
        "out/smoke/notebooks/03_rl_VTAO_0_smoke.ipynb",
        "out/smoke/figures/rl_Base_0_curves.png",
        "out/smoke/eval/VTAO/0.csv",
        "out/smoke/eval/Base/0.csv",
        "out/smoke/tables/main.md",
        "out/smoke/tables/ablation.md",
        "out/smoke/notebooks/05_report_smoke.html",
    ):
        assert (tmp_path / name).stat().st_size > 1000, name
    # The run ends by printing how its evaluation compares with the committed record's, method by method.
    diff = (tmp_path / "out/smoke/tables/record_diff.md").read_text()
    assert "against the committed record" in diff and diff in first.stdout
    for method in ("VTAO", "Base"):
        assert any(line.startswith(f"| {method} | seen |") for line in diff.splitlines()), diff
    again = _snakemake("--cores", "2", "--configfile", smoke, cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "Nothing to be done" in again.stdout + again.stderr
    # A pre-training setting reruns pre-training and what follows it, not the capture.
    changed = _snakemake(
        "-n", "--cores", "2", "--configfile", smoke, "--config", "pretrain={epochs: 3}", cwd=tmp_path
    )
    jobs = _job_counts(changed.stdout + changed.stderr)
    assert jobs.get("pretrain") == 1 and "capture" not in jobs and "process" not in jobs
    assert (
        jobs.get("rl_stage1") == 1 and jobs.get("report") == 1
    )  # VTAO's runs follow its encoder; Base's do not
    # Rerunning one method's part (Base) rewrites the report, which still lists VTAO's run beside Base's.
    partial = _snakemake("--cores", "2", "--configfile", smoke, "--config", "variants=[Base]", cwd=tmp_path)
    assert partial.returncode == 0, partial.stderr[-3000:]
    rows = {
        cells[0]: cells
        for line in (tmp_path / "out/smoke/tables/main.md").read_text().splitlines()
        if line.startswith("| ") and (cells := [c.strip() for c in line.strip("|").split("|")])
    }
    for method in ("VTAO", "Base"):  # Method, Honest seen, ..., Data
        assert rows[method][1] != "not run" and rows[method][-1].startswith("1 seed, run "), rows[method]
    assert rows["VTA"][1] == "not run"
