"""Retargeting speed and quality: ms per frame per hand and vector residuals on a synthetic human motion.

Prints one JSON object to stdout and, with ``--out``, also writes it atomically. The motion is a smooth
human joint trajectory (``--frames`` frames at 30 Hz, each joint a sum of two sinusoids of 0.1-0.6 Hz
over the central 70 % of its range, seeded), through ``human_keypoints`` with the default proportions,
for both hands (each its own seed). It is retargeted frame by frame in this single process, each frame
warm-started from the one before (the first from the neutral guess), with the suggested vector scale and
with 1.0. Per-frame wall times (``time.perf_counter``) give the median and p90 ms per frame per hand,
both hands pooled; the process CPU time per frame is beside them (on a free core they agree). Residuals
are the 20 robot-minus-scaled-human vector distances of every frame and hand, in mm.

Usage: ``python benchmarks/retarget_speed.py [--frames 300] [--out FILE]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
from bench_common import emit_json  # noqa: E402

from vtao_lib.data.human_hand import HUMAN_JOINT_LIMITS, HandProportions, human_keypoints
from vtao_lib.data.retarget import Retargeter, suggested_vector_scale, vector_residuals

FPS = 30.0
SEEDS = {"right": 0, "left": 1}
TARGETS = {"ms_per_frame_median": 10.0, "residual_mm_median": 10.0}  # upper bounds, at the suggested scale


def human_motion(frames: int, seed: int) -> np.ndarray:
    """(frames, 22) smooth human joint angles within the central 70 % of each joint's range."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None] / FPS  # (T, 1) s
    n = len(HUMAN_JOINT_LIMITS)
    freq, phase = rng.uniform(0.1, 0.6, (2, n)), rng.uniform(0.0, 2 * np.pi, (2, n))
    wave = 0.6 * np.sin(2 * np.pi * freq[0] * t + phase[0]) + 0.4 * np.sin(2 * np.pi * freq[1] * t + phase[1])
    lo, hi = HUMAN_JOINT_LIMITS[:, 0], HUMAN_JOINT_LIMITS[:, 1]
    return lo + (hi - lo) * (0.5 + 0.35 * wave)  # (T, 22)


def retarget_timed(retargeter: Retargeter, keypoints: np.ndarray) -> tuple[np.ndarray, list, list]:
    """(T, 21, 3) -> (T, 24) q, wall and CPU seconds per frame (warm start as ``retarget_sequence``)."""
    q, out, wall, cpu = None, [], [], []
    for frame in keypoints:
        start, start_cpu = time.perf_counter(), time.process_time()
        q = retargeter.retarget(frame, q)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
        out.append(q)
    return np.array(out), wall, cpu


def _stats(values, factor: float) -> dict:
    v = np.asarray(values) * factor
    return {"median": round(float(np.median(v)), 3), "p90": round(float(np.percentile(v, 90)), 3)}


def run(frames: int) -> dict:
    started = time.perf_counter()
    proportions = HandProportions.default()
    suggested = suggested_vector_scale(proportions)
    motions = {side: human_keypoints(human_motion(frames, s), side, proportions) for side, s in SEEDS.items()}
    cases = {}
    for name, scale in (("suggested_scale", suggested), ("scale_1", 1.0)):
        wall, cpu, residuals, tip_residuals = [], [], [], []
        for side, keypoints in motions.items():
            q, w, c = retarget_timed(Retargeter(side, vector_scale=scale), keypoints)
            wall += w
            cpu += c
            res = np.array(
                [vector_residuals(qt, kp, side, scale) for qt, kp in zip(q, keypoints, strict=True)]
            )
            residuals.append(res.ravel())
            tip_residuals.append(res[:, 3::4].ravel())  # wrist -> tip vectors
        cases[name] = {
            "vector_scale": round(scale, 4),
            "ms_per_frame_per_hand": _stats(wall, 1e3),
            "cpu_ms_per_frame_per_hand": _stats(cpu, 1e3),
            "residual_mm": _stats(np.concatenate(residuals), 1e3),
            "tip_residual_mm": _stats(np.concatenate(tip_residuals), 1e3),
        }
    main = cases["suggested_scale"]
    targets = {
        "ms_per_frame_median": main["ms_per_frame_per_hand"]["median"],
        "residual_mm_median": main["residual_mm"]["median"],
    }
    targets = {
        k: {"value": v, "target": f"<= {TARGETS[k]:g}", "met": v <= TARGETS[k]} for k, v in targets.items()
    }
    return {
        "benchmark": "retarget_speed",
        "config": None,
        "frames_per_hand": frames,
        "hands": list(SEEDS),
        "fps": FPS,
        "single_process": True,
        "suggested_vector_scale": round(suggested, 4),
        "cases": cases,
        "targets": targets,
        "all_met": all(t["met"] for t in targets.values()),
        "machine": {
            "nproc": len(os.sched_getaffinity(0)),
            "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()],
            "python": platform.python_version(),
            "numpy": np.__version__,
            "processor": platform.processor() or platform.machine(),
        },
        "wall_s": round(time.perf_counter() - started, 1),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300, help="frames per hand (default: %(default)s)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here (atomically)")
    args = parser.parse_args(argv)
    if args.frames < 1:
        parser.error(f"--frames: expected a positive number, got {args.frames}")
    emit_json(run(args.frames), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
