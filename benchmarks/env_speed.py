"""Environment speed of both physics backends side by side: steps/s without and with rgb, overhead, workers.

Each backend (``env.backend``: pybullet, mujoco) is measured in the same run, one after the other, with the
same actions; ``mujoco_over_pybullet`` gives the ratios.

Prints one JSON object to stdout (anything PyBullet prints goes to stderr) and, with ``--out``, also
writes it atomically. Every measurement is repeated ``REPEATS`` times and reported as the median with the
repeats beside it.

* ``env``: control steps/s of one env in this process, random actions in [-1, 1] from a seeded numpy
  Generator, episodes reset as needed (resets are timed too); without rgb (tactile, joint_pos, joint_vel,
  object_state) and with rgb at each of ``RGB_SIZES`` px.
* ``raw``: the same number of control steps done on the same scene as bare physics substeps
  (``scene.step_physics``: ``p.stepSimulation`` or ``mj_step``), plus one render per step with rgb.
  ``overhead = env_time / raw_time - 1`` is what the env adds over the physics and the renderer. The raw
  scene gets no actions, so its hands hold their reset pose while the env's move (more contacts, costlier
  physics): this overhead also counts the physics of moving hands. The env and raw runs of one repeat follow
  each other, so a load change on the machine hits both; the reported overhead is the median of the per-
  repeat overheads.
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

import functools
import importlib.metadata
import os
import platform
import statistics
import sys
import time

import numpy as np
from bench_common import check_target, counted_main

REPEATS = 3
RGB_SIZES = (64, 96, 224)
NO_RGB_KEYS = ("tactile", "joint_pos", "joint_vel", "object_state")
SEED = 0
BACKENDS = ("pybullet", "mujoco")
TARGETS = {  # backend -> name -> (comparison, threshold)
    "pybullet": {
        "no_rgb_steps_per_s": (">=", 150.0),
        "rgb_96_steps_per_s": (">=", 100.0),
        "overhead": ("<=", 0.15),
        "two_worker_ratio": (">=", 1.6),
    },
    "mujoco": {
        "no_rgb_steps_per_s": (">=", 400.0),
        "rgb_96_steps_per_s": (">=", 150.0),
        "overhead": ("<=", 0.15),
        "two_worker_ratio": (">=", 1.7),
        "no_rgb_over_pybullet": (">=", 3.0),
    },
}


def backend_config(config_path: str, backend: str):
    """The profile with ``env.backend`` set."""
    import dataclasses

    from vtao_lib.config import load_config

    cfg = load_config(config_path)
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, backend=backend))


def make_env(config_path: str, backend: str, obs_keys: tuple[str, ...], image_size: int | None = None):
    """A stage-1 env on every seen bottle; a module-level function so that workers can unpickle it."""
    from vtao_lib.sim.env import BimanualBottleCapEnv

    cfg = backend_config(config_path, backend)
    return BimanualBottleCapEnv(stage=1, obs_keys=obs_keys, image_size=image_size, config=cfg)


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
    env.reset(seed=seed)
    scene, substeps = env.scene, env.scene.substeps
    start, t = time.perf_counter(), 0
    for action in actions:
        scene.apply_action(np.asarray(action, dtype=np.float64))
        scene.step_physics(substeps)
        if image_size is not None:
            scene.render(env.camera, image_size)
        t += 1
        if t >= env.episode_length:  # the env's truncation (stage 1 ends no other way on finite physics)
            env.reset()
            t = 0
    return time.perf_counter() - start


def time_raw(env, steps: int, image_size: int | None, seed: int) -> float:
    """Seconds for ``steps`` control steps of bare physics (+ one render each) on the env's scene."""
    env.reset(seed=seed)
    scene, substeps = env.scene, env.scene.substeps
    start = time.perf_counter()
    for _ in range(steps):
        scene.step_physics(substeps)
        if image_size is not None:
            scene.render(env.camera, image_size)
    return time.perf_counter() - start


def single_process(config_path: str, backend: str, steps: int) -> dict:
    """Env and raw steps/s and the overhead for the no-rgb case and each rgb size."""
    cases = {"no_rgb": (NO_RGB_KEYS, None)}
    cases.update({f"rgb_{s}": (("rgb", *NO_RGB_KEYS), s) for s in RGB_SIZES})
    out = {}
    for name, (keys, size) in cases.items():
        env = make_env(config_path, backend, keys, size)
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


def workers(config_path: str, backend: str, steps: int) -> dict:
    """SubprocVecEnv(2) against DummyVecEnv(1), no rgb; the ratio is the median of per-repeat ratios."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    factory = functools.partial(make_env, config_path, backend, NO_RGB_KEYS, None)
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
        "mujoco": importlib.metadata.version("mujoco"),
        "numpy": np.__version__,
        "stable_baselines3": importlib.metadata.version("stable-baselines3"),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
    }


def physics_settings(cfg) -> dict:
    """The stepping settings of the profile's backend."""
    phys = cfg.env.physics
    hz = cfg.env.mujoco.physics_hz if cfg.env.backend == "mujoco" else phys.physics_hz
    return {
        "physics_hz": hz,
        "control_hz": phys.control_hz,
        "substeps": hz // phys.control_hz,
        "episode_length": cfg.env.episode_length,
    }


def measure_backend(config_path: str, backend: str, steps: int) -> dict:
    single = single_process(config_path, backend, steps)
    return {
        "physics": physics_settings(backend_config(config_path, backend)),
        "single_process": single,
        "workers": workers(config_path, backend, steps),
    }


def backend_targets(backend: str, result: dict, pybullet: dict | None) -> dict:
    targets, single = TARGETS[backend], result["single_process"]
    speed = {name: case["env_steps_per_s"]["median"] for name, case in single.items()}
    checks = {
        "no_rgb_steps_per_s": check_target(targets, "no_rgb_steps_per_s", speed["no_rgb"]),
        "rgb_96_steps_per_s": check_target(targets, "rgb_96_steps_per_s", speed["rgb_96"]),
        **{
            f"overhead_{name}": check_target(targets, "overhead", case["overhead"]["median"])
            for name, case in single.items()
        },
        "two_worker_ratio": check_target(targets, "two_worker_ratio", result["workers"]["ratio"]["median"]),
    }
    if pybullet is not None:
        ratio = (
            single["no_rgb"]["env_steps_per_s"]["median"]
            / pybullet["single_process"]["no_rgb"]["env_steps_per_s"]["median"]
        )
        checks["no_rgb_over_pybullet"] = check_target(targets, "no_rgb_over_pybullet", ratio)
    return checks


def run(config_path: str, steps: int) -> dict:
    from vtao_lib.config import load_config

    cfg = load_config(config_path)
    started = time.perf_counter()
    machine = machine_info()
    results = {backend: measure_backend(config_path, backend, steps) for backend in BACKENDS}
    targets = {
        backend: backend_targets(
            backend, results[backend], None if backend == "pybullet" else results["pybullet"]
        )
        for backend in BACKENDS
    }
    ratios = {
        name: round(
            results["mujoco"]["single_process"][name]["env_steps_per_s"]["median"]
            / results["pybullet"]["single_process"][name]["env_steps_per_s"]["median"],
            3,
        )
        for name in results["pybullet"]["single_process"]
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
        "backends": results,
        "mujoco_over_pybullet": ratios,
        "targets": targets,
        "all_met": {backend: all(t["met"] for t in checks.values()) for backend, checks in targets.items()},
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "wall_s": round(time.perf_counter() - started, 1),
    }


def main(argv: list[str] | None = None) -> int:
    return counted_main(__doc__, run, "steps", 600, "control steps per measurement", argv)


if __name__ == "__main__":
    sys.exit(main())
