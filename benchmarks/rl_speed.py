"""RL speed: env steps/s of curriculum PPO runs, VTAO (frozen encoder, rgb) and Base, 1 and 2 workers.

Prints one JSON object to stdout (anything PyBullet prints goes to stderr); ``--out`` also writes it
atomically. Each case builds the envs and the PPO of a stage-1 training run exactly as
``vtao_lib.rl.curriculum`` does (``make_policy_env``, ``new_ppo``: the profile's rl settings, n_steps per
env) with ``rl.n_envs`` set to 1 (``DummyVecEnv``) or 2 (forked ``SubprocVecEnv`` workers), trains one
warm-up iteration, then times ``--iterations`` PPO iterations, ``REPEATS`` times (median reported):

* ``steps_per_s``: env steps per wall second of whole iterations (rollouts and PPO updates);
* ``rollout_steps_per_s``: env steps per second of the rollouts alone;
* VTAO only, ``encoder_share``: seconds in the frozen encoder / seconds of the vector env steps
  (``EncoderFeatures.encoder_share``: step_async to the end of step_wait, the encoder included).

``two_worker_ratio`` = steps/s with 2 workers / with 1 (target >= 1.6; bounded by the free cores). The
encoder is the profile's VTAO model (``pretrain.model`` sizes at ``env.image_size``) built by
``vtao_lib.models.build_model`` with random weights seeded by ``cfg.seed`` and frozen as ``load_encoder``
would (``FrozenEncoder``): its speed does not depend on its weights, so no pre-training run is needed.

Usage: ``python benchmarks/rl_speed.py [--config config/default.yaml] [--iterations 2] [--out FILE]``.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from bench_common import check_target, counted_main, verdict  # noqa: E402
from env_speed import machine_info  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

from vtao_lib.config import Config, load_config  # noqa: E402
from vtao_lib.models import build_model  # noqa: E402
from vtao_lib.models.encoder import FrozenEncoder  # noqa: E402
from vtao_lib.rl.curriculum import make_policy_env, new_ppo  # noqa: E402

REPEATS = 3
SEED = 0
TARGETS = {"two_worker_ratio": (">=", 1.6), "encoder_share": ("<=", 0.25)}


class RolloutTimer(BaseCallback):
    """Wall seconds spent collecting rollouts."""

    def __init__(self):
        super().__init__()
        self.seconds, self._start = 0.0, 0.0

    def _on_rollout_start(self) -> None:
        self._start = time.perf_counter()

    def _on_rollout_end(self) -> None:
        self.seconds += time.perf_counter() - self._start

    def _on_step(self) -> bool:
        return True


def random_encoder(cfg: Config) -> FrozenEncoder:
    """The profile's VTAO encoder with random weights (seeded), frozen."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        return FrozenEncoder(build_model("VTAO", cfg.pretrain, cfg.env.image_size))


def time_case(cfg: Config, variant: str, n_envs: int, iterations: int, encoder: FrozenEncoder | None) -> dict:
    """Steps/s (whole iterations and rollouts) and the encoder share of ``REPEATS`` timed runs."""
    cfg = dataclasses.replace(cfg, rl=dataclasses.replace(cfg.rl, n_envs=n_envs))
    iteration_steps = cfg.rl.n_steps * n_envs
    venv = make_policy_env(cfg, variant, 1, encoder, "cpu")
    m: dict[str, list[float]] = {"steps_per_s": [], "rollout_steps_per_s": [], "encoder_share": []}
    with tempfile.TemporaryDirectory() as board:
        try:
            model = new_ppo(cfg, variant, venv, SEED, "cpu", Path(board))
            model.learn(iteration_steps)  # warm-up: first resets, allocations
            for _ in range(REPEATS):
                timer = RolloutTimer()
                if encoder is not None:
                    venv.reset_timers()
                start = time.perf_counter()
                model.learn(iterations * iteration_steps, callback=timer, reset_num_timesteps=False)
                wall = time.perf_counter() - start
                m["steps_per_s"].append(iterations * iteration_steps / wall)
                m["rollout_steps_per_s"].append(iterations * iteration_steps / timer.seconds)
                if encoder is not None:
                    m["encoder_share"].append(venv.encoder_share)
        finally:
            venv.close()
    out = {"variant": variant, "n_envs": n_envs, "steps_per_iteration": iteration_steps}
    out.update({key: _summary(values) for key, values in m.items() if values})
    return out


def _summary(values: list[float]) -> dict:
    return {"median": round(statistics.median(values), 4), "repeats": [round(v, 4) for v in values]}


def run(config_path: str, iterations: int) -> dict:
    cfg = load_config(config_path)
    if cfg.rl.threads:
        torch.set_num_threads(cfg.rl.threads)
    started = time.perf_counter()
    machine = machine_info()
    encoder = random_encoder(cfg)
    cases = {
        f"{variant}_{n}": time_case(cfg, variant, n, iterations, encoder if variant == "VTAO" else None)
        for variant in ("VTAO", "Base")
        for n in (1, 2)
    }
    ratios = {
        v: cases[f"{v}_2"]["steps_per_s"]["median"] / cases[f"{v}_1"]["steps_per_s"]["median"]
        for v in ("VTAO", "Base")
    }
    targets = {
        "two_worker_ratio": check_target(TARGETS, "two_worker_ratio", round(ratios["VTAO"], 4)),
        **{
            f"encoder_share_{n}": check_target(
                TARGETS, "encoder_share", cases[f"VTAO_{n}"]["encoder_share"]["median"]
            )
            for n in (1, 2)
        },
    }
    return {
        "benchmark": "rl_speed",
        "config": config_path,
        "profile": cfg.name,
        "stage": 1,
        "iterations": iterations,
        "repeats": REPEATS,
        "image_size": cfg.env.image_size,
        "encoder": {
            "variant": "VTAO",
            "weights": "random (build_model, seeded)",
            **dataclasses.asdict(cfg.pretrain.model),
        },
        "rl": {
            key: getattr(cfg.rl, key) for key in ("n_steps", "batch_size", "n_epochs", "net_arch", "threads")
        },
        "machine": machine,
        "cases": cases,
        "two_worker_ratio": {v: round(r, 4) for v, r in ratios.items()},
        "targets": targets,
        **verdict(targets, started),
    }


def main(argv: list[str] | None = None) -> int:
    return counted_main(__doc__, run, "iterations", 2, "PPO iterations per timed run", argv)


if __name__ == "__main__":
    sys.exit(main())
