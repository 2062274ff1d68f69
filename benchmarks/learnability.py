"""Is the bottle-cap task learnable, honestly? PPO on the privileged state, stage 1 then stage 2.

Trains stable-baselines3 PPO on (joint_pos, joint_vel, object_state) for the learnability budgets of a
profile, evaluates deterministic policies along training, evaluates the final stage-1 policy again with
the physics substeps doubled, and prints one JSON object with the curves, the targets and whether each was
met. Training curves go to <out>/curve.csv as they happen. A stage that an earlier run of the same config
finished is reused, so an interrupted run resumes at the stage it was in.

    python benchmarks/learnability.py --config config/default.yaml --out artifacts/learnability
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import pandas as pd
import torch
from bench_common import with_provenance
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import VecNormalize

from vtao_lib.config import load_config, to_dict, with_substeps_scaled
from vtao_lib.figures.rl import rollout_strip
from vtao_lib.figures.study import plot_training_curves
from vtao_lib.provenance import provenance
from vtao_lib.rl.episode_stats import EpisodeStatsCallback, append_csv_row, window_means
from vtao_lib.rl.learners import make_learner
from vtao_lib.study.learners import (
    arm_vec_env,
    evaluate,
    rollout_frames,
)

TARGETS = {
    "stage1_honest_success_min": 0.30,
    "stage2_honest_success_above": 0.0,
    "doubled_substeps_keep_min": 0.70,
}


class PeriodicEval(BaseCallback):
    """Deterministic evaluation every ``every`` steps; results kept in ``self.points``."""

    def __init__(self, cfg, stage: int, every: int, episodes: int, seed: int):
        super().__init__()
        self.cfg, self.stage, self.every, self.episodes, self.seed = cfg, stage, every, episodes, seed
        self.points: list[dict] = []
        self._next = every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.every
            self.run()
        return True

    def run(self) -> None:
        summaries = evaluate(self.model, self.model.get_env(), self.cfg, self.stage, self.episodes, self.seed)
        point = {"stage": self.stage, "timesteps": self.num_timesteps, **window_means(summaries)}
        self.points.append(point)
        print(f"[eval] {json.dumps(point)}", file=sys.stderr, flush=True)


def _load_stage(cfg, stage: int, out: Path) -> tuple[PPO, VecNormalize]:
    """The saved model of a stage and the observation normaliser it was trained behind."""
    norm = VecNormalize.load(str(out / f"stage{stage}_vecnormalize.pkl"), arm_vec_env(cfg, stage, 1, 0))
    return PPO.load(str(out / f"stage{stage}_model.zip"), device="cpu"), norm


def _finished_stage(cfg, stage: int, out: Path):
    """A stage of an earlier run with this very config: (model, norm, rows, evals, wall), else None."""
    done = out / f"stage{stage}_done.json"
    if not done.exists():
        return None
    record = json.loads(done.read_text())
    if record["config"] != to_dict(cfg):
        return None
    model, norm = _load_stage(cfg, stage, out)
    print(f"[resume] stage {stage} of an earlier run is reused", file=sys.stderr, flush=True)
    return model, norm, record["rows"], record["evals"], record["wall_s"]


def train_stage(cfg, stage: int, out: Path, init_from: Path | None, seed: int):
    """Train one stage, or reuse it when an earlier run of the same config finished it; returns the model,
    its VecNormalize, the curve rows, the evaluation points and the wall time."""
    finished = _finished_stage(cfg, stage, out)
    if finished is not None:
        return finished
    lc = cfg.learnability
    model_path, norm_path = out / f"stage{stage}_model.zip", out / f"stage{stage}_vecnormalize.pkl"
    steps = lc.stage1_timesteps if stage == 1 else lc.stage2_timesteps
    venv = arm_vec_env(cfg, stage, lc.n_envs, seed)
    if init_from is not None:
        norm = VecNormalize.load(str(init_from.with_name(f"stage{stage - 1}_vecnormalize.pkl")), venv)
        model = PPO.load(str(init_from), env=norm, device="cpu")
    else:
        norm = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=lc.gamma)
        model = make_learner(norm, lc, seed)
    stats = EpisodeStatsCallback(out / "curve.csv", stage)
    evals = PeriodicEval(cfg, stage, lc.eval_every, lc.eval_episodes, seed=10_000 + 1000 * stage)
    start = time.perf_counter()
    model.learn(steps, callback=CallbackList([stats, evals]), reset_num_timesteps=True, progress_bar=False)
    evals.run()
    wall = time.perf_counter() - start
    _atomic(lambda tmp: model.save(tmp), model_path, ".zip")
    _atomic(lambda tmp: norm.save(tmp), norm_path, ".pkl")
    norm.close()
    record = {"config": to_dict(cfg), "rows": stats.rows, "evals": evals.points, "wall_s": wall}
    text = json.dumps(record, default=float)
    _atomic(lambda tmp: Path(tmp).write_text(text), out / f"stage{stage}_done.json", ".json")
    return model, norm, stats.rows, evals.points, wall


def _restart_curve(cfg, out: Path) -> None:
    """curve.csv keeps the rows of a reusable stage 1 and nothing of an interrupted stage."""
    (out / "curve.csv").unlink(missing_ok=True)
    done = out / "stage1_done.json"
    if done.exists() and json.loads(done.read_text())["config"] == to_dict(cfg):
        for row in json.loads(done.read_text())["rows"]:
            append_csv_row(out / "curve.csv", row)


def _atomic(write, path: Path, suffix: str) -> None:
    tmp = path.with_name(path.name + ".tmp" + suffix)
    write(str(tmp))
    os.replace(tmp, path)


def make_figures(cfg, out: Path, figures: Path, evals: list, stage1: tuple, stage2: tuple) -> list[str]:
    """Training curves and a frame strip of each stage's final policy; returns the paths."""
    curve = pd.read_csv(out / "curve.csv")
    made_by = provenance(cfg, "benchmarks/learnability.py")
    paths = [
        plot_training_curves(curve, evals, cfg.env.honesty, figures / f"learnability_{cfg.name}.png", made_by)
    ]
    for stage, (model, norm) in enumerate((stage1, stage2), start=1):
        frames = rollout_frames(model, norm, cfg, stage, 8, 30_000)
        paths.append(
            rollout_strip(frames, figures / f"learnability_{cfg.name}_stage{stage}_frames.png", made_by)
        )
    return [str(path) for path in paths]


def publish(result: dict, out: Path, report: Path, profile: str) -> str:
    """Write the result JSON into ``out`` and, with the curve CSV, into ``report``; returns the JSON text."""
    text = json.dumps(with_provenance(result), indent=2, default=float)
    report.mkdir(parents=True, exist_ok=True)
    for path in (out / "learnability.json", report / f"learnability_{profile}.json"):
        _atomic(lambda tmp, path=path: Path(tmp).write_text(text), path, ".json")
    curve = (out / "curve.csv").read_text()
    _atomic(lambda tmp: Path(tmp).write_text(curve), report / f"learnability_{profile}_curve.csv", ".csv")
    return text


def replot(cfg, out: Path, figures: Path, report: Path) -> None:
    """Figures from a finished run's models, curve and JSON (no training)."""
    result = json.loads((out / "learnability.json").read_text())
    loaded = [_load_stage(cfg, stage, out) for stage in (1, 2)]
    evals = result["stage1"]["evals"] + result["stage2"]["evals"]
    result["figures"] = make_figures(cfg, out, figures, evals, *loaded)
    print(publish(result, out, report, cfg.name))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", default="config/default.yaml")
    parser.add_argument("--out", default="artifacts/learnability")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--figures", default="results/benchmarks", help="curve and frame figures")
    parser.add_argument("--replot", action="store_true", help="only redraw the figures of a finished run")
    parser.add_argument("--report", default="results/benchmarks", help="folder of the published JSON, curve")
    args = parser.parse_args()
    cfg = load_config(args.config)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.replot:
        replot(cfg, out, Path(args.figures), Path(args.report))
        return
    _restart_curve(cfg, out)

    model1, norm1, curve1, evals1, wall1 = train_stage(cfg, 1, out, None, args.seed)
    final1 = evals1[-1]
    doubled = evaluate(model1, norm1, with_substeps_scaled(cfg, 2), 1, cfg.learnability.eval_episodes, 20_000)
    doubled_stats = window_means(doubled)
    model2, norm2, curve2, evals2, wall2 = train_stage(cfg, 2, out, out / "stage1_model.zip", args.seed)
    final2 = evals2[-1]

    keep = doubled_stats["honest_success"] / final1["honest_success"] if final1["honest_success"] > 0 else 0.0
    result = {
        "config": args.config,
        "privileged_keys": ["joint_pos", "joint_vel", "object_state"],
        "stage1": {"timesteps": cfg.learnability.stage1_timesteps, "wall_s": wall1, "final_eval": final1,
                   "evals": evals1, "curve_last": curve1[-1] if curve1 else None},
        "stage1_doubled_substeps": doubled_stats,
        "stage2": {"timesteps": cfg.learnability.stage2_timesteps, "wall_s": wall2, "final_eval": final2,
                   "evals": evals2, "curve_last": curve2[-1] if curve2 else None},
        "targets": TARGETS,
        "met": {
            "stage1_honest_success": final1["honest_success"] >= TARGETS["stage1_honest_success_min"],
            "stage2_honest_success": final2["honest_success"] > TARGETS["stage2_honest_success_above"],
            "doubled_substeps_keep": keep >= TARGETS["doubled_substeps_keep_min"],
        },
        "doubled_substeps_keep_ratio": keep,
        "curve_csv": str(out / "curve.csv"),
    }  # fmt: skip
    result["figures"] = make_figures(
        cfg, out, Path(args.figures), evals1 + evals2, (model1, norm1), (model2, norm2)
    )
    print(publish(result, out, Path(args.report), cfg.name))


if __name__ == "__main__":
    torch.set_num_threads(1)  # the workers need the cores; the policy is a small MLP
    main()
