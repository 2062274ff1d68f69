"""The learnability benchmark's machinery: moving-average statistics and a tiny-budget run end to end."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from vtao_lib.figures import png_provenance
from vtao_lib.rl.episode_stats import COLUMNS, WINDOW, append_csv_row, window_means

ROOT = Path(__file__).resolve().parents[1]


def _summary(success: bool, angle: float) -> dict:
    return {
        "success": success,
        "honest_success": False,
        "cap_angle": angle,
        "explained_fraction": 0.5,
        "max_penetration": 0.001,
        "max_contact_force": 10.0,
        "peak_cap_speed": 2.0,
        "honest_success_v1": success,
        "stick_fraction": 0.8 if success else 0.2,
        "peak_cap_contact_force": 30.0,
        "peak_hinge_speed": 12.0,
        "peak_hand_joint_speed": 4.0 + angle,
    }


def test_window_means_by_hand():
    means = window_means(
        [_summary(True, 5.0), _summary(False, 1.0), _summary(False, 0.0), _summary(True, 6.0)]
    )
    assert means["success"] == pytest.approx(0.5)
    assert means["cap_angle"] == pytest.approx(3.0)
    assert means["honest_success"] == 0.0
    assert means["honest_success_v1"] == pytest.approx(0.5)
    assert means["stick_fraction"] == pytest.approx(0.5)
    assert means["peak_hand_joint_speed"] == pytest.approx(7.0)  # 4 + the mean angle
    assert math.isnan(window_means([])["success"])
    assert WINDOW == 10  # the paper's moving average over the last ten episodes


def test_csv_rows_append_with_one_header(tmp_path):
    path = tmp_path / "curve.csv"
    append_csv_row(path, {"stage": 1, "iteration": 1, "success": 0.1})
    append_csv_row(path, {"stage": 1, "iteration": 2, "success": 0.2})
    rows = list(csv.DictReader(path.open()))
    assert [r["iteration"] for r in rows] == ["1", "2"]
    assert list(rows[0]) == list(COLUMNS)


def test_tiny_budget_run_trains_both_stages_and_reports(tmp_path):
    out, figures = tmp_path / "run", tmp_path / "figures"
    script, smoke = str(ROOT / "benchmarks/learnability.py"), str(ROOT / "config/smoke.yaml")
    cmd = [sys.executable, script, "--config", smoke, "--out", str(out), "--figures", str(figures)]
    cmd += ["--report", str(tmp_path / "report")]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-2000:]
    result = json.loads(run.stdout)
    assert set(result["met"]) == {"stage1_honest_success", "stage2_honest_success", "doubled_substeps_keep"}
    assert (out / "stage1_model.zip").exists() and (out / "stage2_model.zip").exists()
    stages = [row["stage"] for row in csv.DictReader((out / "curve.csv").open())]
    assert stages[0] == "1" and stages[-1] == "2"
    assert result["stage1"]["final_eval"]["timesteps"] >= 256
    assert json.loads((tmp_path / "report/learnability_smoke.json").read_text()) == result
    assert list(result["provenance"]["config"]) == [smoke]
    for path in result["figures"]:
        assert Path(path).stat().st_size > 1000
        assert png_provenance(path)["created_by"] == "benchmarks/learnability.py"
    # A second run of the same config reuses both finished stages instead of training them again.
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "[resume] stage 1" in again.stderr and "[resume] stage 2" in again.stderr
    rerun = json.loads(again.stdout)
    assert rerun["stage1"]["evals"] == result["stage1"]["evals"]
    assert rerun["stage2"]["curve_last"] == result["stage2"]["curve_last"]


def test_a_resumed_curve_keeps_the_columns_it_was_started_with(tmp_path):
    path = tmp_path / "curve.csv"
    path.write_text("stage,iteration,success\n1,1,0.1\n")  # a run from before columns were added
    append_csv_row(path, {"stage": 1, "iteration": 2, "success": 0.2, "stick_fraction": 0.7})
    rows = list(csv.DictReader(path.open()))
    assert [r["iteration"] for r in rows] == ["1", "2"] and list(rows[1]) == ["stage", "iteration", "success"]
