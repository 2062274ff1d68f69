"""Random actions on a backend: no success, no NaN, no penetration through the cap, over many steps.

Uniform random actions in [-1, 1] from a seeded Generator, stage 1, every seen bottle in turn, episodes of
the profile's length. Prints one JSON object (and writes it with ``--out``): successes (raw and honest),
physics errors, the deepest penetration, the largest control-step contact force and cap angle, steps/s.

    python benchmarks/random_actions.py --backend mujoco --steps 100000 --out FILE.json
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np
from bench_common import check_target, emit_json

TARGETS = {"successes": ("<=", 0), "physics_errors": ("<=", 0), "max_penetration_mm": ("<=", 5.0)}


def run(config: str, backend: str, steps: int, seed: int) -> dict:
    from vtao_lib.config import load_config
    from vtao_lib.sim.env import BimanualBottleCapEnv

    cfg = load_config(config)
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, backend=backend))
    env = BimanualBottleCapEnv(stage=1, bottles="seen", obs_keys=("joint_pos",), config=cfg)
    rng = np.random.default_rng(seed)
    episodes, successes, honest, errors = 0, 0, 0, 0
    pen, force, angle = 0.0, 0.0, 0.0
    start = time.perf_counter()
    env.reset(seed=seed)
    try:
        for k in range(steps):
            _, _, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, 46))
            if terminated or truncated:
                s = info["episode_summary"]
                episodes += 1
                successes += int(s["success"])
                honest += int(s["honest_success"])
                errors += int(s["physics_error"])
                pen, force = max(pen, s["max_penetration"]), max(force, s["max_contact_force"])
                angle = max(angle, abs(s["cap_angle"]))
                env.reset(seed=seed + k + 1)
    finally:
        env.close()
    wall = time.perf_counter() - start
    result = {"successes": successes, "physics_errors": errors, "max_penetration_mm": round(1000 * pen, 3)}
    return {
        "benchmark": "random_actions",
        "backend": backend,
        "config": config,
        "steps": steps,
        "seed": seed,
        "episodes": episodes,
        **result,
        "honest_successes": honest,
        "max_contact_force": round(force, 2),
        "max_abs_cap_angle": round(angle, 3),
        "steps_per_s": round(steps / wall, 1),
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "targets": {name: check_target(TARGETS, name, value) for name, value in result.items()},
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/default.yaml")
    parser.add_argument("--backend", choices=("pybullet", "mujoco"), default="mujoco")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    emit_json(run(args.config, args.backend, args.steps, args.seed), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
