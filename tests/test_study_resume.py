"""Exact resume of the study's learners (issue 31 §1): a run stopped (its budget spent, or kill -9 in the
middle of an iteration) and resumed equals the uninterrupted run bit for bit, PPO and SAC, stages 1 and 2."""

import io
import json
import os
import pickle
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pandas as pd
import pytest
import torch

ROOT = Path(__file__).resolve().parents[1]
TINY = {
    "ppo": ("honest_ppo_mujoco.yaml", {"eval_every": 64, "n_steps": 32, "batch_size": 16, "n_epochs": 1}),
    "sac": (
        "honest_sac_mujoco.yaml",
        {"eval_every": 64, "learning_starts": 16, "batch_size": 16, "buffer_size": 500},
    ),
}
WALL_CLOCK = "train_minutes"  # the one column a resume may change: wall time (documented)


def _arm(tmp_path: Path, learner: str) -> Path:
    base, settings = TINY[learner]
    lines = [f"inherit: {ROOT / 'config' / 'study' / base}", "env:", "  episode_length: 8", "bottles:"]
    lines += ["  seen: [0, 1]", "learnability:", *(f"  {k}: {v}" for k, v in settings.items())]
    path = tmp_path / f"tiny_{learner}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _command(config: Path, where: Path, steps: int, *extra: str) -> list[str]:
    return [
        sys.executable, str(ROOT / "benchmarks" / "study.py"), "--config", str(config), "--steps", str(steps),
        "--episodes-per-bottle", "1", "--log-every", "16", "--out", str(where / "runs"),
        "--artifacts", str(where / "ckpt"), *extra,
    ]  # fmt: skip


def _run(config: Path, where: Path, steps: int, *extra: str) -> subprocess.CompletedProcess:
    run = subprocess.run(_command(config, where, steps, *extra), capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    return run


def _state(where: Path, config: Path, stage: int) -> dict:
    """Everything a run leaves that must not depend on an interruption: the learner's weights and
    optimiser, the normaliser's statistics, the evaluations, curve rows and last evaluation's episodes."""
    ckpt = where / "ckpt" / config.stem / "0" / ("stage2" if stage == 2 else "")
    runs = where / "runs" / config.stem / "0" / ("stage2" if stage == 2 else "")
    with zipfile.ZipFile(ckpt / "model.zip") as z:
        tensors = {
            name: torch.load(io.BytesIO(z.read(name)), weights_only=False)
            for name in z.namelist()
            if name.endswith(".pth") and name != "pytorch_variables.pth"
        }
    with open(ckpt / "vecnormalize.pkl", "rb") as f:
        norm = pickle.load(f)
    tables = {
        name: pd.read_csv(runs / name, keep_default_na=False).drop(columns=[WALL_CLOCK]).to_dict("list")
        for name in ("evals.csv", "curve.csv")
    }
    episodes = json.loads((runs / "last_eval_episodes.json").read_text())
    return {
        "tensors": tensors,
        "obs_rms": {k: (v.mean.tolist(), v.var.tolist(), v.count) for k, v in norm.obs_rms.items()},
        "ret_rms": (norm.ret_rms.mean.tolist(), norm.ret_rms.var.tolist(), norm.ret_rms.count),
        "tables": tables,
        "episodes": episodes,
        "timesteps": json.loads((ckpt / "state.json").read_text())["timesteps"],
    }


def _assert_same(a: dict, b: dict) -> None:
    assert a["timesteps"] == b["timesteps"]
    assert a["tables"] == b["tables"] and a["episodes"] == b["episodes"]
    assert a["obs_rms"] == b["obs_rms"] and a["ret_rms"] == b["ret_rms"]
    assert a["tensors"].keys() == b["tensors"].keys()
    for name, saved in a["tensors"].items():
        flat_a, flat_b = _tensors(saved), _tensors(b["tensors"][name])
        assert flat_a.keys() == flat_b.keys(), name
        for key, value in flat_a.items():
            assert torch.equal(value, flat_b[key]), f"{name}: {key}"


def _tensors(obj, prefix="") -> dict:
    """The tensors of a (nested) state dict, by path."""
    if isinstance(obj, torch.Tensor):
        return {prefix: obj}
    if isinstance(obj, dict):
        return {k: v for key, value in obj.items() for k, v in _tensors(value, f"{prefix}/{key}").items()}
    if isinstance(obj, list | tuple):
        return {k: v for i, value in enumerate(obj) for k, v in _tensors(value, f"{prefix}/{i}").items()}
    return {prefix: torch.tensor(float(obj))} if isinstance(obj, int | float) else {}


@pytest.mark.slow
@pytest.mark.parametrize("learner", ["ppo", "sac"])
def test_a_budget_extended_run_equals_the_uninterrupted_one_bit_for_bit(tmp_path, learner):
    config = _arm(tmp_path, learner)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    _run(config, whole, 150)
    first = _run(config, parts, 90)  # stops at a boundary (PPO 96, SAC 90), off the grid of 64: evaluated
    assert "[resume]" not in first.stderr
    second = _run(config, parts, 150)
    assert f"[resume] {config.stem}/0 at " in second.stderr and ", exactly" in second.stderr
    _assert_same(_state(whole, config, 1), _state(parts, config, 1))
    again = _run(config, parts, 150)  # a finished run is up to date, never resumed
    assert "[up to date]" in again.stderr and "[resume]" not in again.stderr
    if learner == "ppo":  # stage 2 from those weights, interrupted the same way
        _run(config, whole, 100, "--stage", "2")
        _run(config, parts, 40, "--stage", "2")
        resumed = _run(config, parts, 100, "--stage", "2")
        assert f"[resume] {config.stem}/0/stage2 at " in resumed.stderr
        _assert_same(_state(whole, config, 2), _state(parts, config, 2))


@pytest.mark.slow
def test_a_run_killed_mid_iteration_resumes_from_its_checkpoint_as_if_never_stopped(tmp_path):
    config = _arm(tmp_path, "ppo")
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    _run(config, whole, 200)
    state = killed / "ckpt" / config.stem / "0" / "state.json"
    proc = subprocess.Popen(
        _command(config, killed, 10**6), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    try:
        deadline = time.time() + 300
        while not (state.exists() and json.loads(state.read_text())["timesteps"] >= 64):
            assert proc.poll() is None and time.time() < deadline, "the run ended before its first checkpoint"
            time.sleep(0.05)
        time.sleep(0.7)  # into the iterations after it: env steps and curve rows past the checkpoint
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    resumed = _run(config, killed, 200)
    assert ", exactly" in resumed.stderr
    _assert_same(_state(whole, config, 1), _state(killed, config, 1))


def test_a_checkpoint_from_before_exact_resumes_is_not_continued(tmp_path):
    """An old checkpoint (no resume snapshot) asked to train further stops, naming what to move away;
    within its budget it still serves the checks of its final policy."""
    config = _arm(tmp_path, "ppo")
    _run(config, tmp_path, 40)
    ckpt = tmp_path / "ckpt" / config.stem / "0"
    (ckpt / "model.resume.pkl").unlink()
    assert "[up to date]" in _run(config, tmp_path, 40).stderr
    refused = subprocess.run(_command(config, tmp_path, 100), capture_output=True, text=True, timeout=300)
    assert refused.returncode != 0
    assert (
        "written before exact resumes" in refused.stderr and "move it and the run's folder" in refused.stderr
    )
