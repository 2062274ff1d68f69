"""Environment speed: steps/s of ``BimanualBottleCapEnv`` without and with rgb, its overhead, two workers.

Prints one JSON object to stdout (anything PyBullet prints goes to stderr) and, with ``--out``, also
writes it atomically. Every measurement is repeated ``REPEATS`` times and reported as the median with the
repeats beside it.

* ``env``: control steps/s of one env in this process, random actions in [-1, 1] from a seeded numpy
  Generator, episodes reset as needed (resets are timed too); without rgb (tactile, joint_pos, joint_vel,
  object_state) and with rgb at each of ``RGB_SIZES`` px.
* ``raw``: the same number of control steps done on the same scene as only ``p.stepSimulation`` x
  substeps (plus one ``env.camera.render`` per step with rgb). ``overhead = env_time / raw_time - 1`` is
  what the env adds over the physics and the renderer. The raw scene gets no actions, so its hands hold
  their reset pose while the env's move (more contacts, costlier physics): this overhead also counts
  the physics of moving hands. The env and raw runs of one repeat follow each other, so a load change on
  the machine hits both; the reported overhead is the median of the per-repeat overheads.
* ``raw_actuated`` (diagnostic, no target): the raw loop with the env's own actions replayed through
  ``env.scene.apply_action`` and the env's resets, i.e. the same physics trajectory as the env run;
  ``overhead_vs_actuated`` is then only the env's measurements (per-substep contacts and honesty),
  observations and rewards.
* CPU seconds of this process are recorded beside wall seconds: on a shared machine
  ``env_steps_per_cpu_s`` shows the speed the env would have on a free core.
* ``workers``: stable-baselines3 ``SubprocVecEnv`` with 2 workers against ``DummyVecEnv`` with 1 (no rgb),
  total env steps/s of each and their ratio. The ratio is bounded by the free cores of the machine.

Usage: ``python benchmarks/env_speed.py [--config config/default.yaml] [--steps 600] [--out FILE]``.
"""

from __future__ import annotations

import argparse
import functools
import importlib.metadata
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from bench_common import check_target, emit_json

REPEATS = 3
RGB_SIZES = (64, 96, 224)
NO_RGB_KEYS = ("tactile", "joint_pos", "joint_vel", "object_state")
SEED = 0
TARGETS = {  # name -> (comparison, threshold)
    "no_rgb_steps_per_s": (">=", 150.0),
    "rgb_96_steps_per_s": (">=", 100.0),
    "overhead": ("<=", 0.15),
    "two_worker_ratio": (">=", 1.6),
}


def make_env(config_path: str, obs_keys: tuple[str, ...], image_size: int | None = None):
    """A stage-1 env on every seen bottle; a module-level function so that workers can unpickle it."""
    from vtao_lib.sim.env import BimanualBottleCapEnv

    return BimanualBottleCapEnv(stage=1, obs_keys=obs_keys, image_size=image_size, config=config_path)


def random_actions(steps: int, seed: int) -> np.ndarray:
    """[steps, 46] float32 actions uniform in [-1, 1] from a seeded numpy Generator."""
    return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(steps, 46)).astype(np.float32)


def time_env(env, actions: np.ndarray, seed: int) -> tuple[float, float]:
    """Wall and CPU seconds for one env step per action, resetting when an episode ends."""
    env.reset(seed=seed)
    start, cpu = time.perf_counter(), time.process_time()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - start, time.process_time() - cpu


def time_raw_actuated(env, actions: np.ndarray, image_size: int | None, seed: int) -> float:
    """Seconds for the env's physics trajectory without its measurements: actions, substeps, render."""
    import pybullet as p

    env.reset(seed=seed)
    scene, client, substeps = env.scene, env.scene.client, env.scene.substeps
    start, t = time.perf_counter(), 0
    for action in actions:
        scene.apply_action(np.asarray(action, dtype=np.float64))
        for _ in range(substeps):
            p.stepSimulation(physicsClientId=client)
        if image_size is not None:
            env.camera.render(image_size, client)
        t += 1
        if t >= env.episode_length:  # the env's truncation (stage 1 ends no other way on finite physics)
            env.reset()
            t = 0
    return time.perf_counter() - start


def time_raw(env, steps: int, image_size: int | None, seed: int) -> float:
    """Seconds for ``steps`` control steps of bare physics (+ one render each) on the env's scene."""
    import pybullet as p

    env.reset(seed=seed)
    client, substeps = env.scene.client, env.scene.substeps
    start = time.perf_counter()
    for _ in range(steps):
        for _ in range(substeps):
            p.stepSimulation(physicsClientId=client)
        if image_size is not None:
            env.camera.render(image_size, client)
    return time.perf_counter() - start


def single_process(config_path: str, steps: int) -> dict:
    """Env and raw steps/s and the overhead for the no-rgb case and each rgb size."""
    cases = {"no_rgb": (NO_RGB_KEYS, None)}
    cases.update({f"rgb_{s}": (("rgb", *NO_RGB_KEYS), s) for s in RGB_SIZES})
    out = {}
    for name, (keys, size) in cases.items():
        env = make_env(config_path, keys, size)
        m: dict[str, list[float]] = {k: [] for k in ("env", "cpu", "raw", "act", "overhead", "over_act")}
        for r in range(REPEATS):
            actions = random_actions(steps, SEED + r)
            t_env, t_cpu = time_env(env, actions, SEED + r)
            t_raw = time_raw(env, steps, size, SEED + r)
            t_act = time_raw_actuated(env, actions, size, SEED + r)
            for key, value in (
                ("env", steps / t_env), ("cpu", steps / t_cpu), ("raw", steps / t_raw),
                ("act", steps / t_act), ("overhead", t_env / t_raw - 1.0), ("over_act", t_env / t_act - 1.0),
            ):  # fmt: skip
                m[key].append(value)
        env.close()
        out[name] = {
            "obs_keys": list(keys),
            "image_size": size,
            "env_steps_per_s": _summary(m["env"]),
            "env_steps_per_cpu_s": _summary(m["cpu"]),
            "raw_steps_per_s": _summary(m["raw"]),
            "overhead": _summary(m["overhead"]),
            "raw_actuated_steps_per_s": _summary(m["act"]),
            "overhead_vs_actuated": _summary(m["over_act"]),
        }
    return out


def vec_steps_per_s(vec, steps: int, rng: np.random.Generator) -> float:
    """Total env steps/s of a VecEnv over ``steps`` vector steps (it resets finished envs itself)."""
    vec.reset()
    shape = (vec.num_envs, *vec.action_space.shape)
    start = time.perf_counter()
    for _ in range(steps):
        vec.step(rng.uniform(-1.0, 1.0, size=shape).astype(np.float32))
    return vec.num_envs * steps / (time.perf_counter() - start)


def workers(config_path: str, steps: int) -> dict:
    """SubprocVecEnv(2) against DummyVecEnv(1), no rgb; the ratio is the median of per-repeat ratios."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    factory = functools.partial(make_env, config_path, NO_RGB_KEYS, None)
    one = DummyVecEnv([factory])
    two = SubprocVecEnv([factory, factory])
    one.seed(SEED)
    two.seed(SEED)
    rng = np.random.default_rng(SEED)
    sps_one, sps_two, ratio = [], [], []
    try:
        for _ in range(REPEATS):
            a = vec_steps_per_s(one, steps, rng)
            b = vec_steps_per_s(two, steps, rng)
            sps_one.append(a)
            sps_two.append(b)
            ratio.append(b / a)
    finally:
        one.close()
        two.close()
    return {
        "obs_keys": list(NO_RGB_KEYS),
        "steps_per_worker": steps,
        "dummy_1_worker_steps_per_s": _summary(sps_one),
        "subproc_2_workers_steps_per_s": _summary(sps_two),
        "ratio": _summary(ratio),
    }


def _summary(values: list[float]) -> dict:
    return {"median": round(statistics.median(values), 4), "repeats": [round(v, 4) for v in values]}


def machine_info() -> dict:
    return {
        "nproc": len(os.sched_getaffinity(0)),
        "cpu_count": os.cpu_count(),
        "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()],
        "python": platform.python_version(),
        "pybullet": importlib.metadata.version("pybullet"),
        "numpy": np.__version__,
        "stable_baselines3": importlib.metadata.version("stable-baselines3"),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
    }


def run(config_path: str, steps: int) -> dict:
    from vtao_lib.config import load_config

    cfg = load_config(config_path)
    phys = cfg.env.physics
    started = time.perf_counter()
    machine = machine_info()
    single = single_process(config_path, steps)
    two = workers(config_path, steps)
    targets = {
        "no_rgb_steps_per_s": check_target(
            TARGETS, "no_rgb_steps_per_s", single["no_rgb"]["env_steps_per_s"]["median"]
        ),
        "rgb_96_steps_per_s": check_target(
            TARGETS, "rgb_96_steps_per_s", single["rgb_96"]["env_steps_per_s"]["median"]
        ),
        **{
            f"overhead_{name}": check_target(TARGETS, "overhead", case["overhead"]["median"])
            for name, case in single.items()
        },
        "two_worker_ratio": check_target(TARGETS, "two_worker_ratio", two["ratio"]["median"]),
    }
    return {
        "benchmark": "env_speed",
        "config": config_path,
        "profile": cfg.name,
        "stage": 1,
        "steps": steps,
        "repeats": REPEATS,
        "seed": SEED,
        "machine": machine,
        "physics": {
            "physics_hz": phys.physics_hz,
            "control_hz": phys.control_hz,
            "substeps": phys.physics_hz // phys.control_hz,
            "solver_iterations": phys.solver_iterations,
            "episode_length": cfg.env.episode_length,
        },
        "single_process": single,
        "workers": two,
        "targets": targets,
        "all_met": all(t["met"] for t in targets.values()),
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "wall_s": round(time.perf_counter() - started, 1),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/default.yaml", help="YAML profile (default: %(default)s)")
    parser.add_argument("--steps", type=int, default=600, help="control steps per measurement")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here (atomically)")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps: expected a positive number, got {args.steps}")
    # PyBullet's C code prints to file descriptor 1: keep stdout for the JSON alone.
    json_fd = os.dup(1)
    sys.stdout.flush()
    os.dup2(2, 1)
    try:
        result = run(args.config, args.steps)
    finally:
        sys.stdout.flush()
        os.dup2(json_fd, 1)
        os.close(json_fd)
    emit_json(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
