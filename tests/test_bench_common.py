"""The benchmarks' shared pieces: a value judged against its target, the closing keys, the command line."""

import json
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from bench_common import check_target, counted_main, verdict  # noqa: E402

TARGETS = {"speed": (">=", 400.0), "overhead": ("<=", 0.15)}


def test_check_target_in_both_directions():
    assert check_target(TARGETS, "speed", 400.0) == {"value": 400.0, "target": ">= 400", "met": True}
    assert check_target(TARGETS, "speed", 399.9)["met"] is False
    assert check_target(TARGETS, "overhead", 0.16) == {"value": 0.16, "target": "<= 0.15", "met": False}
    assert check_target(TARGETS, "overhead", 0.1)["met"] is True


def test_verdict_needs_every_target():
    met, missed = {"met": True}, {"met": False}
    assert verdict({"a": met, "b": met}, started=0.0)["all_met"] is True
    closing = verdict({"a": met, "b": missed}, started=0.0)
    assert closing["all_met"] is False and len(closing["load_average_after"]) == 3 and closing["wall_s"] > 0


def test_counted_main_runs_once_and_writes_the_json(tmp_path, capfd):
    calls = []

    def run(config: str, steps: int) -> dict:
        calls.append((config, steps))
        os.write(1, b"engine chatter\n")  # C code writing to fd 1 goes to stderr: stdout is the JSON alone
        return {"steps": steps}

    out = tmp_path / "result.json"
    assert (
        counted_main("A benchmark.\nMore.", run, "steps", 600, "steps", ["--steps", "7", "--out", str(out)])
        == 0
    )
    assert calls == [("config/default.yaml", 7)]
    assert json.loads(out.read_text()) == {"steps": 7}
    captured = capfd.readouterr()
    assert json.loads(captured.out) == {"steps": 7} and "engine chatter" in captured.err
    with pytest.raises(SystemExit):
        counted_main("A benchmark.", run, "steps", 600, "steps", ["--steps", "0"])
    assert "--steps: expected a positive number, got 0" in capfd.readouterr().err
    assert len(calls) == 1
