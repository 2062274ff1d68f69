"""Environment speed of both physics backends side by side: steps/s without and with rgb, overhead, workers.

Each backend (``env.backend``: pybullet, mujoco) is measured in the same run, one after the other, with the
same actions; ``mujoco_over_pybullet`` gives the ratios.

Prints one JSON object to stdout (anything PyBullet prints goes to stderr) and, with ``--out``, also
writes it atomically. Every measurement is repeated ``REPEATS`` times and reported as the median with the
repeats beside it.

* ``env``: control steps/s of one env in this process, random actions in [-1, 1] from a seeded numpy
  Generator, episodes reset as needed (resets are timed too, after one untimed reset on each bottle has
  paid its one-time costs: the model's compilation, the pre-grasp solve); without rgb (tactile,
  joint_pos, joint_vel, object_state) and with rgb at each of ``RGB_SIZES`` px.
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
  observations and rewards; ``overhead_vs_actuated_cpu`` is the same ratio of this process's CPU seconds
  (what the target judges: on a shared machine a wall-clock ratio of two runs one after the other moves
  with the load, 24-53 % in one run here, while the CPU seconds of a single-threaded loop do not).
* CPU seconds of this process are recorded beside wall seconds: on a shared machine
  ``env_steps_per_cpu_s`` shows the speed the env would have on a free core.
* ``workers``: stable-baselines3 ``SubprocVecEnv`` with 2 workers against ``DummyVecEnv`` with 1 (no rgb),
  total env steps/s of each and their ratio, each env reset once on every bottle first (a worker is a
  fresh process: without it the 2 workers' timed steps paid the pre-grasp solves the 1 had paid before).
  The ratio is bounded by the free cores of the machine.
* ``baseline`` (with ``--baseline DIR``, a checkout of the commit before, e.g. ``git worktree add DIR
  HEAD~1``): the MuJoCo single-process cases measured first on that checkout's ``vtao_lib`` by this script
  in a subprocess, and ``speedup_over_baseline`` = env steps/s now / then, per case (targets: >= 1.35
  without rgb, >= 1.2 at 96 px; ``overhead_vs_actuated`` without rgb <= 30 %).

Usage: ``python benchmarks/env_speed.py [--config config/default.yaml] [--steps 600] [--baseline DIR]
[--out FILE]``.
"""

from __future__ import annotations

import argparse
import functools
import importlib.metadata
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from bench_common import check_target, emit_json, stdout_for_json_only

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
        # lean bookkeeping and pairs that can touch: against the commit before, in the same run
        "overhead_vs_actuated_no_rgb": ("<=", 0.30),
        "speedup_no_rgb": (">=", 1.35),
        "speedup_rgb_96": (">=", 1.2),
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


def time_raw_actuated(env, actions: np.ndarray, image_size: int | None, seed: int) -> tuple[float, float]:
    """Wall and CPU seconds for the env's physics trajectory without its measurements: actions, substeps,
    render."""
    env.reset(seed=seed)
    scene, substeps = env.scene, env.scene.substeps
    start, cpu, t = time.perf_counter(), time.process_time(), 0
    for action in actions:
        scene.apply_action(np.asarray(action, dtype=np.float64))
        scene.step_physics(substeps)
        if image_size is not None:
            scene.render(env.camera, image_size)
        t += 1
        if t >= env.episode_length:  # the env's truncation (stage 1 ends no other way on finite physics)
            env.reset()
            t = 0
    return time.perf_counter() - start, time.process_time() - cpu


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
        for bottle in env.bottle_ids:  # each bottle's one-time costs (model, pre-grasp) before the clock
            env.reset(seed=SEED, options={"bottle": bottle})
        keys = ("env", "cpu", "raw", "act", "overhead", "over_act", "over_act_cpu")
        m: dict[str, list[float]] = {k: [] for k in keys}
        for r in range(REPEATS):
            actions = random_actions(steps, SEED + r)
            t_env, t_cpu = time_env(env, actions, SEED + r)
            t_raw = time_raw(env, steps, size, SEED + r)
            t_act, t_act_cpu = time_raw_actuated(env, actions, size, SEED + r)
            for key, value in (
                ("env", steps / t_env), ("cpu", steps / t_cpu), ("raw", steps / t_raw),
                ("act", steps / t_act), ("overhead", t_env / t_raw - 1.0), ("over_act", t_env / t_act - 1.0),
                ("over_act_cpu", t_cpu / t_act_cpu - 1.0),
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
            "overhead_vs_actuated_cpu": _summary(m["over_act_cpu"]),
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
    for vec in (one, two):  # every worker pays each bottle's one-time costs before the clock, as above
        for bottle in vec.get_attr("bottle_ids")[0]:
            vec.env_method("reset", seed=SEED, options={"bottle": bottle})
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
    if backend == "mujoco":
        checks["overhead_vs_actuated_no_rgb"] = check_target(
            targets, "overhead_vs_actuated_no_rgb", single["no_rgb"]["overhead_vs_actuated_cpu"]["median"]
        )
        for name, ratio in result.get("speedup_over_baseline", {}).items():
            if f"speedup_{name}" in targets:
                checks[f"speedup_{name}"] = check_target(targets, f"speedup_{name}", ratio)
    if pybullet is not None:
        ratio = (
            single["no_rgb"]["env_steps_per_s"]["median"]
            / pybullet["single_process"]["no_rgb"]["env_steps_per_s"]["median"]
        )
        checks["no_rgb_over_pybullet"] = check_target(targets, "no_rgb_over_pybullet", ratio)
    return checks


def baseline_single_process(baseline: Path, config_path: str, backend: str, steps: int) -> dict:
    """``single_process`` of ``backend`` measured on another checkout's ``vtao_lib`` (``baseline``, e.g. a
    worktree of the commit before), by this script in a subprocess with that checkout first on its path and
    as its working directory: a relative ``config_path`` is that checkout's own profile of the name."""
    command = [sys.executable, str(Path(__file__).resolve()), "--config", config_path, "--steps", str(steps)]
    command += ["--single-only", backend]
    env = {**os.environ, "PYTHONPATH": str(baseline.resolve())}
    done = subprocess.run(command, cwd=baseline, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"the baseline at {baseline} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout)


def baseline_commit(baseline: Path) -> str:
    done = subprocess.run(["git", "-C", str(baseline), "rev-parse", "HEAD"], capture_output=True, text=True)
    return done.stdout.strip() or f"unknown (git: {done.stderr.strip()})"


def run(config_path: str, steps: int, baseline: Path | None = None) -> dict:
    from vtao_lib.config import load_config

    cfg = load_config(config_path)
    started = time.perf_counter()
    machine = machine_info()
    before = None
    if baseline is not None:  # first, so that both runs see the machine as quiet as it is at the start
        before = baseline_single_process(baseline, config_path, "mujoco", steps)
    results = {backend: measure_backend(config_path, backend, steps) for backend in BACKENDS}
    if before is not None:
        now = results["mujoco"]["single_process"]
        results["mujoco"]["baseline"] = {"checkout": str(baseline), "commit": baseline_commit(baseline)}
        results["mujoco"]["baseline"]["single_process"] = before
        results["mujoco"]["speedup_over_baseline"] = {
            name: round(now[name]["env_steps_per_s"]["median"] / before[name]["env_steps_per_s"]["median"], 3)
            for name in now
        }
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/default.yaml", help="YAML profile (default: %(default)s)")
    parser.add_argument("--steps", type=int, default=600, help="control steps per measurement")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here (atomically)")
    parser.add_argument(
        "--baseline", type=Path, default=None, help="a checkout of the commit before (git worktree add)"
    )
    parser.add_argument("--single-only", choices=BACKENDS, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error(f"--steps: expected a positive number, got {args.steps}")
    if args.baseline is not None and not (args.baseline / "vtao_lib").is_dir():
        parser.error(f"--baseline: {args.baseline} holds no vtao_lib/ (expected a checkout of the project)")
    with stdout_for_json_only():
        if args.single_only:
            result = single_process(args.config, args.single_only, args.steps)
        else:
            result = run(args.config, args.steps, args.baseline)
    emit_json(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
