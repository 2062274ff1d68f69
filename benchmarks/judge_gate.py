"""Everything committed, judged again by gate v2 (the per-substep gate): the scripted twists and the study's
committed policies, every gate quantity per episode, beside the verdict of gate v1 they were committed
under.

    python benchmarks/judge_gate.py --out results/benchmarks/gate_v2.json

Sets (``SCRIPTED``, ``POLICIES``), each a list of episodes with their summaries' gate quantities:

* the scripted twists (``sim/pinch_gait``, ``sim/scripted``) on the seen bottles at the study's evaluation
  seeds (``study/learners.EVAL_SEED``), 2 episodes a bottle: the references gate v2 is calibrated on;
* each committed policy of the study under four conditions: the seen bottles at the study's seeds (its own
  evaluation), fresh seeds (``FRESH_SEED``), the unseen bottles, and the physics at 2x substeps.

``--table JSON`` writes the markdown table of a result (``JSON`` with ``.md``) and runs nothing.

Per set: gate v1, gate v2 and raw success rates, how often each check of gate v2 fails, and the smallest,
median and largest value of each gate quantity; with ``--per-episode`` the episodes too; ``--sets`` picks
some.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
from bench_common import emit_json, stdout_for_json_only, verdict, write_text
from gait_protocol import gait_episodes

from vtao_lib.config import load_config, with_substeps_scaled
from vtao_lib.sim.honesty import GATE_CHECKS, GATE_QUANTITIES
from vtao_lib.study.committed import load_study_policy, recorded_stage
from vtao_lib.study.learners import EVAL_SEED, run_episodes

ROOT = Path(__file__).resolve().parents[1]
LEARNABILITY = ROOT / "results" / "benchmarks" / "learnability"
SCRIPTED = {  # name -> (profile, stage, episodes per bottle)
    "fingertip_gait_mujoco": ("config/study/baseline_mujoco.yaml", 1, 2),
    "pinch_wrap_mujoco": ("config/study/pinch_wrap_mujoco.yaml", 1, 2),
    "pinch_wrap_mujoco_stage2": ("config/study/pinch_wrap_mujoco.yaml", 2, 2),
    "pinch_wrap_pybullet": ("config/study/pinch_wrap.yaml", 1, 1),
}
POLICIES = {  # name -> the committed policy's folder
    "pinch_stage1": LEARNABILITY / "pinch_guard_asym_explained_ppo_mujoco/2/policy",
    "pinch_wrap_hold_stage2": LEARNABILITY
    / "pinch_wrap_hold_guard_asym_explained_ppo_mujoco/1/stage2/policy",
    "gait_params_residual": LEARNABILITY / "gait_params_guard_asym_ppo_mujoco/0/policy",
}
CONDITIONS = ("seen", "fresh_seeds", "unseen", "substeps_x2")
FRESH_SEED = 70_000  # reset seed of bottle b, episode k under "fresh_seeds": FRESH_SEED + 100 * b + k
EPISODES_PER_BOTTLE = 2
SPREAD = {"min": np.min, "median": np.median, "max": np.max}
KEPT = ("bottle", "cap_angle", "success", "honest_success_v1", "honest_success", "gate_failures", "steps")


def scripted_set(name: str) -> list[dict]:
    profile, stage, per_bottle = SCRIPTED[name]
    return gait_episodes(load_config(str(ROOT / profile)), per_bottle, stage=stage, summary_keys=None)


def policy_set(name: str, condition: str) -> list[dict]:
    folder = POLICIES[name]
    model, norm, cfg, inputs = load_study_policy(folder, None)
    stage = recorded_stage(folder)
    bottles, first = list(cfg.bottles.seen), EVAL_SEED
    if condition == "unseen":
        bottles = list(cfg.bottles.unseen)
    elif condition == "fresh_seeds":
        first = FRESH_SEED
    elif condition == "substeps_x2":
        cfg = with_substeps_scaled(cfg, 2)
    resets = [(first + 100 * b + k, {"bottle": b}) for b in bottles for k in range(EPISODES_PER_BOTTLE)]
    return run_episodes(model, norm, cfg, stage, bottles, resets, inputs)


def policy_identity(name: str, condition: str) -> dict:
    """The study arm, seed and stage of a committed policy, and the condition it was judged under."""
    folder = POLICIES[name]
    arm, seed = folder.relative_to(LEARNABILITY).parts[:2]
    return {"arm": arm, "seed": int(seed), "stage": recorded_stage(folder), "condition": condition}


def judged(episodes: list[dict], per_episode: bool) -> dict:
    """Rates, failed checks and the spread of each gate quantity over a set's episode summaries."""
    failures = Counter(name for e in episodes for name in e["gate_failures"])
    successes = [e for e in episodes if e["success"]]
    out = {
        "episodes": len(episodes),
        "success": float(np.mean([e["success"] for e in episodes])),
        "honest_success_v1": float(np.mean([e["honest_success_v1"] for e in episodes])),
        "honest_success": float(np.mean([e["honest_success"] for e in episodes])),
        "failed_checks": {name: failures[name] for name, *_ in GATE_CHECKS if failures[name]},
        "failed_checks_of_successes": dict(
            Counter(name for e in successes for name in e["gate_failures"]).most_common()
        ),
        "quantities": {
            q: {stat: float(f([e[q] for e in episodes])) for stat, f in SPREAD.items()}
            for q in GATE_QUANTITIES
        },
    }
    if per_episode:
        out["per_episode"] = [{k: e[k] for k in (*KEPT, *GATE_QUANTITIES) if k in e} for e in episodes]
    return out


TABLE_PEAKS = (  # (quantity, column, format) of the table's peaks: the largest over a set's episodes
    ("peak_cap_contact_force", "cap contact (N)", "{:.0f}"),
    ("peak_body_contact_force", "body contact (N)", "{:.0f}"),
    ("peak_hinge_speed", "cap speed (rad/s)", "{:.1f}"),
    ("peak_hand_joint_speed", "joint speed (rad/s)", "{:.1f}"),
    ("max_hand_contact_force", "hand-hand (N)", "{:.0f}"),
    ("max_bottle_tilt", "tilt (rad)", "{:.2f}"),
    ("max_bottle_shift", "shift (mm)", "{:.0f}"),
)


def markdown(result: dict) -> str:
    """One row per set: episodes, raw / gate v1 / gate v2 success, the smallest stick share, the peaks, and
    the checks that failed its successes."""
    head = ["set", "episodes", "raw", "gate v1", "gate v2", "stick (min)", *(c for _, c, _ in TABLE_PEAKS)]
    lines = ["| " + " | ".join([*head, "failed checks of successes"]) + " |", "|---" * (len(head) + 1) + "|"]
    for name, s in result["sets"].items():
        q = s["quantities"]
        peaks = [
            fmt.format(1000 * q[k]["max"] if k == "max_bottle_shift" else q[k]["max"])
            for k, _, fmt in TABLE_PEAKS
        ]
        failed = ", ".join(f"{k} {n}" for k, n in s["failed_checks_of_successes"].items()) or "-"
        cells = [
            name,
            str(s["episodes"]),
            *(f"{s[k]:.0%}" for k in ("success", "honest_success_v1", "honest_success")),
        ]
        lines.append("| " + " | ".join([*cells, f"{q['stick_fraction']['min']:.2f}", *peaks, failed]) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    names = [*SCRIPTED, *(f"{p}:{c}" for p in POLICIES for c in CONDITIONS)]
    parser.add_argument(
        "--sets", nargs="*", default=names, choices=names, metavar="SET", help=", ".join(names)
    )
    parser.add_argument("--per-episode", action="store_true", help="also each episode's quantities")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--table", type=Path, default=None, help="a result's JSON: write its markdown table")
    args = parser.parse_args(argv)
    if args.table is not None:
        write_text(args.table.with_suffix(".md"), markdown(json.loads(args.table.read_text())))
        return 0
    started, results = time.perf_counter(), {}
    with stdout_for_json_only():
        for name in args.sets:
            if name in SCRIPTED:
                episodes = scripted_set(name)
                results[name] = judged(episodes, args.per_episode)
            else:
                policy, condition = name.split(":")
                episodes = policy_set(policy, condition)
                results[name] = {**policy_identity(policy, condition), **judged(episodes, args.per_episode)}
            print(f"{name}: {results[name]['honest_success']:.0%} gate v2, "
                  f"{results[name]['honest_success_v1']:.0%} gate v1", file=sys.stderr)  # fmt: skip
    profiles = sorted({str(ROOT / SCRIPTED[name][0]) for name in args.sets if name in SCRIPTED})
    result = {"benchmark": "judge_gate", "config": profiles, "sets": results}  # policies: their state.json's
    emit_json({**result, **verdict({}, started)}, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
