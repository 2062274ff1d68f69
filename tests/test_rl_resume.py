"""Exact resume of the curriculum: a run killed (SIGKILL) and resumed equals the uninterrupted one, bit
for bit, in every artifact it saves; a finished stage is up to date, never resumed.

The runs are real CLI runs (``vtao_lib.rl.curriculum.main``) in subprocesses on the tiny VTAO setup of
``test_rl`` with 2 subprocess env workers (8 steps each per iteration), 2 + 2 iterations, a checkpoint
after every iteration; a hook in the subprocess kills it with SIGKILL at a chosen point.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pickle
import signal
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch
import yaml
from stable_baselines3.common.save_util import load_from_zip_file
from test_rl import QUIET, encoder_path, tiny_config  # noqa: F401 (encoder_path: a fixture)

from vtao_lib.config import to_dict
from vtao_lib.eval.protocol import evaluate_policy, write_rows
from vtao_lib.rl import curriculum
from vtao_lib.rl.stage_checkpoint import load_normaliser

# Runs one stage's CLI command; KILL ("checkpoint:N", "step:N" or "row:N") SIGKILLs the process right after
# checkpoint N is committed, at env step N, or after the progress row of iteration N.
RUNNER = """
import json, os, signal, sys
from vtao_lib.rl import curriculum, iteration_log, stage_checkpoint
kill, argv = sys.argv[1], sys.argv[2:]
def hit(kind, value):
    if kill == f"{kind}:{value}":
        os.kill(os.getpid(), signal.SIGKILL)
save, step, row = (stage_checkpoint.save_checkpoint, iteration_log.IterationLog._on_step,
                   iteration_log.IterationLog._on_rollout_end)
def saved(model, stage_dir, state):
    path = save(model, stage_dir, state)
    hit("checkpoint", state["iterations"])
    return path
def stepped(self):
    result = step(self)
    hit("step", self.num_timesteps)
    return result
def rolled(self):
    row(self)
    hit("row", self.num_timesteps // self.iteration_steps)
stage_checkpoint.save_checkpoint = saved
iteration_log.IterationLog._on_step, iteration_log.IterationLog._on_rollout_end = stepped, rolled
curriculum.main(argv)
"""
STEPS = 16  # env steps per iteration: 2 workers x 8
# Not the run's state: wall-clock figures, paths of the run's folder, and where the current process's learn()
# call started (SB3 uses it for its steps/s only).
NOT_STATE = {
    "steps_per_s",
    "seconds",
    "start_time",
    "tensorboard_log",
    "init_from",
    "_num_timesteps_at_start",
}


def run_stage(stage: int, config: Path, out: Path, encoder: Path, kill: str = "-") -> int:
    """Stage ``stage`` of VTAO into ``out`` in its own process, as the workflow runs it; its exit status
    (-SIGKILL when ``kill`` hit)."""
    argv = ["--config", str(config), "--variant", "VTAO", "--seed", "0", "--out", str(out), "--encoder"]
    argv += [str(encoder), "--stage", str(stage)]
    argv += ["--init", str(out / "stage1" / "stage1_final.zip")] if stage == 2 else []
    done = subprocess.run([sys.executable, "-c", RUNNER, kill, *argv], capture_output=True, timeout=300)
    if done.returncode not in (0, -signal.SIGKILL):
        raise AssertionError(done.stderr.decode()[-3000:])
    return done.returncode


def same(a, b, where: str) -> None:
    """Assert ``a`` and ``b`` hold the same values, to the bit (arrays by dtype, shape and bytes)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            if key not in NOT_STATE:
                same(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert a.dtype == b.dtype and torch.equal(a, b), where
    elif isinstance(a, np.ndarray):
        assert (a.dtype, a.shape, a.tobytes()) == (b.dtype, b.shape, b.tobytes()), where
    elif isinstance(a, gym.spaces.Space):  # by value: a space caches its repr when first printed
        assert a == b, where
    elif isinstance(a, np.random.Generator):
        same(a.bit_generator.state, b.bit_generator.state, where)
    elif isinstance(a, float) and math.isnan(a):
        assert isinstance(b, float) and math.isnan(b), where
    elif hasattr(a, "__dict__") and not isinstance(a, type):
        same(vars(a), vars(b), where)
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def contents(path: Path):
    """A saved artifact as values to compare."""
    if path.suffix == ".zip":
        data, params, variables = load_from_zip_file(path, device="cpu")
        episodes = [{k: v for k, v in e.items() if k != "t"} for e in data.pop("ep_info_buffer")]
        return {"data": data, "params": params, "variables": variables, "episodes": episodes}
    if path.suffix == ".pkl":
        return pickle.loads(path.read_bytes())
    if path.suffix == ".csv":
        return pd.read_csv(path).drop(columns=["steps_per_s"]).to_dict("list")
    return json.loads(path.read_text())


def artifacts(out: Path) -> dict[str, object]:
    """Every file the run saved but TensorBoard's event files (wall-clock stamped), by relative path."""
    files = sorted(p for p in out.rglob("*") if p.is_file() and "tensorboard" not in p.parts)
    return {str(p.relative_to(out)): contents(p) for p in files}


def evaluation_csv(cfg, out: Path, encoder: Path, csv: Path) -> bytes:
    bottles = dataclasses.replace(cfg.bottles, seen=[0, 3], unseen=[11])
    job = dataclasses.replace(cfg, bottles=bottles)
    rows = evaluate_policy(job, "VTAO", 0, out / "stage2" / "stage2_final.zip", encoder, log=lambda _: None)
    return write_rows(rows, csv).read_bytes()


def test_a_run_killed_and_resumed_is_the_uninterrupted_one_bit_for_bit(encoder_path, tmp_path):  # noqa: F811
    cfg = tiny_config(n_envs=2, n_steps=8, stage1_iterations=2, stage2_iterations=2, checkpoint_every=1)
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(to_dict(cfg)))
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert [run_stage(stage, config, whole, encoder_path) for stage in (1, 2)] == [0, 0]
    # Stage 1 killed as checkpoint 1 is committed (an iteration boundary), then resumed; stage 2 killed in
    # the middle of iteration 2 (its step 8 of 16; 2 iterations after checkpoint 1), then resumed.
    tries = [(1, "checkpoint:1"), (1, "-"), (2, f"step:{STEPS + 8}"), (2, "-")]
    codes = [run_stage(stage, config, cut, encoder_path, kill) for stage, kill in tries]
    assert codes == [-signal.SIGKILL, 0, -signal.SIGKILL, 0]
    expected, got = artifacts(whole), artifacts(cut)
    assert got.keys() == expected.keys()
    assert {
        "stage1/checkpoints/iteration_00002.resume.pkl",
        "stage2/stage2_final.normaliser.pkl",
    } <= got.keys()
    for name in expected:
        same(got[name], expected[name], name)
    stage2 = contents(cut / "stage2" / "progress.csv")
    assert stage2["iteration"] == [1, 2] and stage2["timesteps"] == [16, 32]
    # Observations averaged: 2 envs' resets + 32 steps in each stage; no extra reset after a resume.
    count = next(iter(load_normaliser(cut / "stage2" / "stage2_final.zip").obs_rms.values())).count
    assert count == pytest.approx(2 * (2 + 32), abs=1e-3)
    assert evaluation_csv(cfg, cut, encoder_path, tmp_path / "cut.csv") == evaluation_csv(
        cfg, whole, encoder_path, tmp_path / "whole.csv"
    )


def test_a_finished_stage_is_up_to_date_not_resumed(tmp_path):
    cfg = tiny_config(stage2_iterations=0)
    final = curriculum.train_stage(cfg, "Base", 0, 1, tmp_path, **QUIET)
    before = {p.name: p.read_bytes() for p in final.parent.glob("stage1_final*")}
    for path in final.parent.glob("stage1_final*"):  # what Snakemake does before it reruns the job
        path.unlink()
    logs = []
    curriculum.train_stage(cfg, "Base", 0, 1, tmp_path, log=logs.append)
    assert {p.name: p.read_bytes() for p in final.parent.glob("stage1_final*")} == before
    assert len(logs) == 1 and "up to date, not retrained" in logs[0] and "restored stage1_final" in logs[0]
    assert list(pd.read_csv(tmp_path / "stage1" / "progress.csv").iteration) == [1]
