"""Notebooks as explorers: defaults that work after ``make smoke`` or fail naming the parameter, and no
output into the committed record."""

import subprocess
import sys
from pathlib import Path

import pytest

from vtao_lib.notebook_paths import ROOT, input_path, output_dir


def test_an_input_is_found_where_the_notebook_runs_or_from_the_repository_root(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert input_path("config_path", "config/smoke.yaml") == str(ROOT / "config/smoke.yaml")  # from the root
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "smoke.yaml").write_text("name: mine\n")
    assert input_path("config_path", "config/smoke.yaml") == "config/smoke.yaml"  # here first
    with pytest.raises(
        FileNotFoundError, match=r"parameter dataset_path = 'no/such.h5'.*make smoke.*-p dataset_path"
    ):
        input_path("dataset_path", "no/such.h5")


def test_outputs_are_made_and_never_go_into_the_committed_record(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert output_dir("figures_dir", "explore/figures") == "explore/figures"
    assert (tmp_path / "explore" / "figures").is_dir()
    for inside in (ROOT / "results" / "default" / "figures", ROOT / "results"):
        with pytest.raises(ValueError, match="inside the committed record"):
            output_dir("figures_dir", str(inside))
    monkeypatch.chdir(ROOT / "notebooks")
    with pytest.raises(ValueError, match="parameter tables_dir"):
        output_dir("tables_dir", "../results/default/tables")


def _papermill(notebook: str, cwd: Path, *params: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "papermill", "--kernel", "python3", str(ROOT / "notebooks" / notebook)]
    return subprocess.run(
        [*command, str(cwd / "ran.ipynb"), *params], cwd=cwd, capture_output=True, text=True
    )


def test_a_notebook_without_its_input_stops_naming_the_parameter(tmp_path):
    run = _papermill("02_pretrain.ipynb", tmp_path, "-p", "dataset_path", "missing/vtao.h5")
    assert run.returncode != 0
    assert "parameter dataset_path = 'missing/vtao.h5'" in run.stdout + run.stderr


@pytest.mark.slow
def test_the_task_notebook_runs_on_its_own_with_its_defaults_and_writes_beside_itself(tmp_path):
    """00_task needs only its profile (config/smoke.yaml, found from the repository's root): its figures go
    to explore/figures where it runs, nothing into results/."""
    record = sorted(p for p in (ROOT / "results").rglob("*") if p.is_file())
    stamps = [p.stat().st_mtime_ns for p in record]
    run = _papermill("00_task.ipynb", tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    assert (tmp_path / "explore" / "figures" / "scene.png").stat().st_size > 1000
    assert sorted(p for p in (ROOT / "results").rglob("*") if p.is_file()) == record
    assert [p.stat().st_mtime_ns for p in record] == stamps
