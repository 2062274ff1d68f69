"""A physics setting against the stroke (issue 29 §2): the same episodes under each value, judged by gate v2.

For each value of one setting (``--setting``: a field of ``env.mujoco`` or, as ``physics.NAME``, of
``env.physics``; ``--also SETTING=JSON`` holds others fixed beside it):

* the scripted pinch twist with the left wrap and the fingertip gait, one episode on each seen bottle at the
  study's evaluation seeds: do the twists that a hand can make still pass?
* the committed stage-1 pinch policy of the study, the same episodes: does its stroke still turn the cap,
  and with which per-substep peaks (it was trained on today's physics: a stroke that stops paying here is
  what the setting is for; a grip learned under it is the next step)?
* uniform random actions (``--random-steps`` control steps, episodes of 100): raw and honest successes,
  the deepest penetration and the largest single contact.

    python benchmarks/physics_probe.py --setting finger_armature --values 0 2e-4 --out FILE.json
    python benchmarks/physics_probe.py --setting contact_solimp --values "[0.5, 0.99, 0.004]"
    python benchmarks/physics_probe.py --setting physics.cap_joint_friction --values 0.05 0.15 \
        --also 'contact_solimp=[0.5, 0.99, 0.004]'
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from bench_common import emit_json, stdout_for_json_only, verdict  # noqa: E402
from gait_protocol import gait_episodes  # noqa: E402
from judge_gate import POLICIES, ROOT, judged  # noqa: E402

from vtao_lib.config import Config, load_config  # noqa: E402
from vtao_lib.sim.env import BimanualBottleCapEnv  # noqa: E402
from vtao_lib.study.committed import load_study_policy, recorded_stage  # noqa: E402
from vtao_lib.study.learners import EVAL_SEED, run_episodes  # noqa: E402

SCRIPTED = {
    "pinch_wrap": "config/study/pinch_wrap_mujoco.yaml",
    "fingertip_gait": "config/study/baseline_mujoco.yaml",
}
RANDOM_SEED = 0


def with_setting(cfg: Config, setting: str, value) -> Config:
    """``cfg`` with ``env.mujoco.<setting>`` (or ``env.physics.<name>`` for ``physics.<name>``) set."""
    section, name = setting.split(".", 1) if "." in setting else ("mujoco", setting)
    changed = dataclasses.replace(getattr(cfg.env, section), **{name: value})
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, **{section: changed}))


def with_settings(cfg: Config, settings: dict) -> Config:
    for setting, value in settings.items():
        cfg = with_setting(cfg, setting, value)
    return cfg


def random_actions(cfg: Config, steps: int) -> dict:
    env = BimanualBottleCapEnv(stage=1, obs_keys=("joint_pos",), config=cfg)
    rng = np.random.default_rng(RANDOM_SEED)
    summaries = []
    try:
        env.reset(seed=RANDOM_SEED)
        for _ in range(steps):
            *_, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, 46))
            if terminated or truncated:
                summaries.append(info["episode_summary"])
                env.reset()
    finally:
        env.close()
    return {
        "steps": steps,
        "episodes": len(summaries),
        "successes": sum(s["success"] for s in summaries),
        "honest_successes": sum(s["honest_success"] for s in summaries),
        "max_penetration": max(s["max_penetration"] for s in summaries),
        "peak_contact_force": max(s["peak_contact_force"] for s in summaries),
        "largest_cap_angle": max(abs(s["cap_angle"]) for s in summaries),
        "physics_errors": sum(s["physics_error"] for s in summaries),
    }


def probe(settings: dict, random_steps: int) -> dict:
    out = {}
    for name, profile in SCRIPTED.items():
        cfg = with_settings(load_config(str(ROOT / profile)), settings)
        out[name] = judged(gait_episodes(cfg, 1, summary_keys=None), per_episode=False)
    model, norm, cfg, inputs = load_study_policy(POLICIES["pinch_stage1"], None)
    cfg = with_settings(cfg, settings)
    resets = [(EVAL_SEED + 100 * b, {"bottle": b}) for b in cfg.bottles.seen]
    stage = recorded_stage(POLICIES["pinch_stage1"])
    out["pinch_stage1_policy"] = judged(
        run_episodes(model, norm, cfg, stage, list(cfg.bottles.seen), resets, inputs), per_episode=False
    )
    if random_steps:
        out["random_actions"] = random_actions(with_settings(load_config(), settings), random_steps)
    return out


def _known(setting: str) -> bool:
    section, name = setting.split(".", 1) if "." in setting else ("mujoco", setting)
    env = load_config().env
    return section in ("mujoco", "physics") and name in {
        f.name for f in dataclasses.fields(getattr(env, section))
    }


def _fixed(text: str) -> tuple[str, object]:
    setting, _, value = text.partition("=")
    return setting, json.loads(value)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--setting", required=True, help="a field of env.mujoco, or physics.NAME of env.physics"
    )
    parser.add_argument(
        "--values", type=json.loads, nargs="+", required=True, help="JSON: 2e-4, [0.5, 0.99, 0.004]"
    )
    parser.add_argument("--also", type=_fixed, nargs="*", default=[], help="SETTING=JSON held beside it")
    parser.add_argument("--random-steps", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    for setting in [args.setting, *(name for name, _ in args.also)]:
        if not _known(setting):
            parser.error(f"{setting!r} is not a field of env.mujoco or (as physics.NAME) of env.physics")
    started = time.perf_counter()
    with stdout_for_json_only():
        fixed = dict(args.also)
        values = {
            json.dumps(value): probe({**fixed, args.setting: value}, args.random_steps)
            for value in args.values
        }
    profiles = [str(ROOT / profile) for profile in SCRIPTED.values()]
    result = {
        "benchmark": "physics_probe",
        "config": profiles,
        "setting": args.setting,
        "also": dict(args.also),
    }
    result["values"] = values
    emit_json({**result, **verdict({}, started)}, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
