"""How gate v2's stick share depends on its slip ratio: the scripted twists against the committed policies.

A contact sticks when its speed about the cap axis is within ``stick_slip_ratio`` x |cap speed| of the
cap's (``sim/honesty.sticks``). This runs one episode on each of 5 seen bottles (0, 2, 4, 6, 8, at the
study's evaluation seeds) per ratio for the fingertip gait, the pinch twist with the left wrap (stage 1)
and two committed policies of the study (``judge_gate.POLICIES``), and prints each episode's stick share.

    python benchmarks/stick_ratio.py --out results/benchmarks/gate_v2_stick_ratio.json
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_common import emit_json, stdout_for_json_only, verdict  # noqa: E402
from gait_protocol import gait_episodes  # noqa: E402
from judge_gate import POLICIES, ROOT  # noqa: E402

from vtao_lib.config import Config, load_config  # noqa: E402
from vtao_lib.study.committed import load_study_policy, recorded_stage  # noqa: E402
from vtao_lib.study.learners import EVAL_SEED, run_episodes  # noqa: E402

RATIOS = (0.1, 0.25, 0.5)
BOTTLES = (0, 2, 4, 6, 8)
SCRIPTED = {
    "fingertip_gait": "config/study/baseline_mujoco.yaml",
    "pinch_wrap": "config/study/pinch_wrap_mujoco.yaml",
}
LEARNED = ("pinch_stage1", "pinch_wrap_hold_stage2")


def with_ratio(cfg: Config, ratio: float) -> Config:
    honesty = dataclasses.replace(cfg.env.honesty, stick_slip_ratio=ratio)
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, honesty=honesty))


def stick_shares(ratio: float) -> dict[str, list[float]]:
    out = {}
    for name, profile in SCRIPTED.items():
        cfg = with_ratio(load_config(str(ROOT / profile)), ratio)
        cfg = dataclasses.replace(cfg, bottles=dataclasses.replace(cfg.bottles, seen=list(BOTTLES)))
        out[name] = [round(e["stick_fraction"], 3) for e in gait_episodes(cfg, 1, summary_keys=None)]
    for name in LEARNED:
        model, norm, cfg, inputs = load_study_policy(POLICIES[name], None)
        resets = [(EVAL_SEED + 100 * b, {"bottle": b}) for b in BOTTLES]
        stage, cfg = recorded_stage(POLICIES[name]), with_ratio(cfg, ratio)
        episodes = run_episodes(model, norm, cfg, stage, list(cfg.bottles.seen), resets, inputs)
        out[name] = [round(e["stick_fraction"], 3) for e in episodes]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    started = time.perf_counter()
    with stdout_for_json_only():
        shares = {str(ratio): stick_shares(ratio) for ratio in RATIOS}
    profiles = [str(ROOT / profile) for profile in SCRIPTED.values()]  # the policies: their state.json's
    result = {
        "benchmark": "stick_ratio",
        "config": profiles,
        "bottles": list(BOTTLES),
        "stick_fraction": shares,
    }
    emit_json({**result, **verdict({}, started)}, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
