"""Evaluation speed: one method's evaluation job at a given size, its wall time, and where the time goes.

Builds what an evaluation job reads, without a workflow run: the profile's encoder of the method with random
weights (seeded; its speed does not depend on them) written as ``encoder.pt``, and a policy trained for one
short PPO iteration by ``rl.curriculum.train_stage`` (zip and normaliser, as the workflow's). Then times
``eval.protocol.evaluate_policy`` as the workflow's ``evaluate`` job runs it, with ``--episodes`` per bottle
on the 15 bottles and ``--robustness`` episodes per bottle at the protocol's substeps factor, on
``--workers`` processes (``evaluation.workers``).

With ``--profile`` a second, single-process run of ``--profile-episodes`` per bottle (no robustness) runs
under cProfile, and the JSON breaks its time down (``PARTS``): env steps, and in them physics (``mj_step``)
and the substep bookkeeping; rendering; resets; pre-grasp solves and model builds; the policy, and in it
the frozen encoder.

    python benchmarks/eval_speed.py [--config config/default.yaml] [--variant VTAO] [--episodes 10]
        [--robustness 10] [--workers 2] [--profile] [--out FILE]
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import pstats
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from bench_common import check_target, emit_json, stdout_for_json_only, verdict  # noqa: E402
from env_speed import machine_info  # noqa: E402

from vtao_lib.config import Config, load_config  # noqa: E402
from vtao_lib.eval.protocol import evaluate_policy  # noqa: E402
from vtao_lib.experiments import get_variant  # noqa: E402
from vtao_lib.models import build_model  # noqa: E402
from vtao_lib.pretrain import write_encoder  # noqa: E402
from vtao_lib.rl import curriculum  # noqa: E402
from vtao_lib.rl.policies import policy_spec, pretrain_source  # noqa: E402

SEED = 0
TARGET_SECONDS = 720.0  # 12 minutes on 2 cores: 10 episodes per bottle and the robustness rerun
# What the profile reports: (file fragment, function name) of the calls whose cumulative time stands for it.
# Nested parts are inside their parent's time: physics and bookkeeping in env steps, pre-grasp solves and
# model builds in resets or in the renderer's first drawing of a bottle, the encoder in the policy.
PARTS = {
    "env_steps": ("sim/env.py", "step"),
    "physics": ("", "mj_step"),
    "bookkeeping": ("substeps.py", "measure"),
    "rendering": ("mujoco/scene.py", "render"),
    "resets": ("sim/env.py", "reset"),
    "pregrasp_solves": ("pregrasp.py", "_solved_once"),
    "model_builds": ("mujoco/model.py", "build_model"),
    "policy": ("trained_policy.py", "act"),
    "encoder": ("encoder_features.py", "encoder_observation"),
}


def job_inputs(cfg: Config, variant: str, folder: Path) -> tuple[Path, Path | None]:
    """(policy zip, encoder.pt or None) of ``variant``: a random-weight encoder and one PPO iteration."""
    name = get_variant(variant).name
    encoder = None
    if policy_spec(name, cfg)[1]:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(SEED)
            model = build_model(pretrain_source(name), cfg.pretrain, cfg.env.image_size)
        encoder = write_encoder(cfg, model, None, folder / "encoder.pt")
    short = dataclasses.replace(cfg.rl, stage1_iterations=1, n_steps=32, batch_size=32, n_epochs=1, n_envs=1)
    policy = curriculum.train_stage(
        dataclasses.replace(cfg, rl=short), name, SEED, 1, folder / "run", encoder, log=lambda _: None
    )
    return policy, encoder


def with_episodes(cfg: Config, episodes: int, robustness: int, workers: int) -> Config:
    ev = dataclasses.replace(
        cfg.evaluation,
        episodes_per_bottle=episodes,
        robustness_episodes_per_bottle=robustness,
        workers=workers,
    )
    return dataclasses.replace(cfg, evaluation=ev)


def timed_job(cfg: Config, variant: str, policy: Path, encoder: Path | None) -> dict:
    start = time.perf_counter()
    rows = evaluate_policy(cfg, variant, SEED, policy, encoder, log=lambda line: print(line, file=sys.stderr))
    seconds = time.perf_counter() - start
    ev = cfg.evaluation
    return {
        "episodes_per_bottle": ev.episodes_per_bottle,
        "robustness_episodes_per_bottle": ev.robustness_episodes_per_bottle,
        "robustness_substeps_factor": ev.robustness_substeps_factor,
        "workers": ev.workers,
        "episodes": len(rows),
        "seconds": round(seconds, 1),
        "seconds_per_episode": round(seconds / len(rows), 2),
    }


def profiled_job(cfg: Config, variant: str, policy: Path, encoder: Path | None) -> dict:
    """Seconds and shares of one single-process run in each of ``PARTS`` (cumulative, nested: see there)."""
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()
    evaluate_policy(cfg, variant, SEED, policy, encoder, log=lambda _: None)
    profiler.disable()
    total = time.perf_counter() - start
    stats = pstats.Stats(profiler).stats  # {(file, line, name): (cc, nc, tottime, cumtime, callers)}
    seconds = {
        part: sum(
            v[3]
            for (file, _, name), v in stats.items()
            if where in file and (name == function or name.endswith(f"{function}>"))
        )
        for part, (where, function) in PARTS.items()
    }
    return {
        "episodes_per_bottle": cfg.evaluation.episodes_per_bottle,
        "profiled_seconds": round(total, 1),
        "seconds": {k: round(v, 2) for k, v in seconds.items()},
        "share": {k: round(v / total, 3) for k, v in seconds.items()},
    }


def run(args: argparse.Namespace) -> dict:
    started = time.perf_counter()
    cfg = load_config(args.config)
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        policy, encoder = job_inputs(cfg, args.variant, Path(tmp))
        job = with_episodes(cfg, args.episodes, args.robustness, args.workers)
        result = {
            "benchmark": "eval_speed",
            "config": args.config,
            "variant": get_variant(args.variant).name,
            "image_size": cfg.env.image_size,
            "machine": machine_info(),
            "job": timed_job(job, args.variant, policy, encoder),
        }
        if args.profile:
            single = with_episodes(cfg, args.profile_episodes, 0, 1)
            result["profile"] = profiled_job(single, args.variant, policy, encoder)
    targets = {}
    if args.episodes == 10 and args.robustness == 10:
        targets["job_seconds"] = check_target(
            {"job_seconds": ("<=", TARGET_SECONDS)}, "job_seconds", result["job"]["seconds"]
        )
    return {**result, "targets": targets, **verdict(targets, started)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--config", default="config/default.yaml")
    parser.add_argument("--variant", default="VTAO")
    parser.add_argument("--episodes", type=int, default=10, help="per bottle (the paper's 10)")
    parser.add_argument("--robustness", type=int, default=10, help="per bottle at the robustness substeps")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--profile", action="store_true", help="also a single-process cProfile breakdown")
    parser.add_argument("--profile-episodes", type=int, default=1)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    with stdout_for_json_only():
        result = run(args)
    emit_json(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
