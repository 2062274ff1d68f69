"""Dataset speed: capture and processing frames/s of the synthetic human capture on one core.

Captures ``--trajectories`` trajectories of the profile (its durations, camera size and rates), times the
demonstration, the streams and the rendering, then the processing (sync, calibration, crop/resize,
binarisation, retargeting of both hands). Prints one JSON object; ``--out`` also writes it atomically.
Frames are visual frames (30 Hz video). ``estimated_profile_minutes`` extrapolates the measured
per-frame costs to the profile's trajectory count and mean duration on ``--cores`` parallel shards.

Usage: ``python benchmarks/dataset_speed.py [--config config/default.yaml] [--trajectories 3] [--out FILE]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_common import emit_json  # noqa: E402
from env_speed import machine_info  # noqa: E402

from vtao_lib.config import load_config  # noqa: E402
from vtao_lib.data import capture as capture_module  # noqa: E402
from vtao_lib.data.process import process_trajectory  # noqa: E402

TARGET_MINUTES = 10.0  # capture + processing of the default profile on 2 cores


def run(config_path: str, trajectories: int, cores: int) -> dict:
    cfg = load_config(config_path)
    cap = cfg.dataset.capture
    per_traj = []
    render_time = 0.0
    original_render = capture_module.render_frames

    def timed_render(*args, **kwargs):
        nonlocal render_time
        start = time.perf_counter()
        out = original_render(*args, **kwargs)
        render_time += time.perf_counter() - start
        return out

    capture_module.render_frames = timed_render
    try:
        for k in range(trajectories):
            render_time = 0.0
            start = time.perf_counter()
            raw = capture_module.capture_trajectory(cap, cfg.seed, k)
            captured = time.perf_counter()
            demo = process_trajectory(raw, cfg.dataset.processing)
            processed = time.perf_counter()
            frames = len(raw.rgb_t)
            per_traj.append(
                {
                    "trajectory": k,
                    "frames": frames,
                    "capture_s": captured - start,
                    "render_s": render_time,
                    "process_s": processed - captured,
                    "retarget_median_mm": 1000 * demo["attrs"]["retarget_residual_median_m"],
                }
            )
    finally:
        capture_module.render_frames = original_render
    frames = sum(r["frames"] for r in per_traj)
    capture_s = sum(r["capture_s"] for r in per_traj)
    process_s = sum(r["process_s"] for r in per_traj)
    mean_frames = cap.rgb_hz * cap.mean_duration
    total_frames = cap.trajectories * mean_frames
    parallel = min(cores, cap.shards)
    minutes = total_frames * (capture_s + process_s) / frames / parallel / 60
    return {
        "benchmark": "dataset_speed",
        "config": config_path,
        "raw_size": [cap.raw_width, cap.raw_height],
        "image_size": cfg.dataset.processing.image_size,
        "render_hands": cap.render_hands,
        "capture_frames_per_s": frames / capture_s,
        "render_share_of_capture": sum(r["render_s"] for r in per_traj) / capture_s,
        "process_frames_per_s": frames / process_s,
        "retarget_ms_per_frame_per_hand": 1000 * process_s / frames / 2,  # upper bound: all of processing
        "retarget_median_mm": statistics.median(r["retarget_median_mm"] for r in per_traj),
        "estimated_profile_minutes": minutes,
        "estimated_profile_frames": total_frames,
        "target_minutes": TARGET_MINUTES,
        "target_met": bool(minutes <= TARGET_MINUTES) if cfg.name == "default" else None,
        "trajectories": per_traj,
        "machine": machine_info(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/default.yaml")
    parser.add_argument("--trajectories", type=int, default=3)
    parser.add_argument("--cores", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here (atomically)")
    args = parser.parse_args(argv)
    result = run(args.config, args.trajectories, args.cores)
    emit_json(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
