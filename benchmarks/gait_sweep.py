"""Which twist-gait settings turn which bottle: a grid over the gait's press and sweep amplitude, scored on
every seen bottle under the learnability study's evaluation protocol (``gait_protocol.py``).

The study's residual learners never turned the bottles the backend's default gait fails (README
"Learnability study"); this measures whether any setting of the gait's two parameters turns them, that is,
whether a per-bottle choice of the gait is a learnable action at all. Prints one JSON object (and writes it
with ``--out``): per grid point, per bottle, honest successes and mean cap angle; per bottle, the best point.

    python benchmarks/gait_sweep.py --press 0.2 0.3 0.5 --amplitude -0.2 -0.3 -0.5 --workers 2 --out FILE
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
from bench_common import emit_json, stdout_for_json_only  # noqa: E402
from gait_protocol import gait_episodes  # noqa: E402

from vtao_lib.config import load_config
from vtao_lib.sim.scripted import GAITS, GaitSettings

ROOT = Path(__file__).resolve().parents[1]


def score_point(config: str, settings: GaitSettings, episodes_per_bottle: int) -> dict:
    """One grid point: per bottle, honest successes, mean cap angle and mean explained share."""
    episodes = gait_episodes(load_config(config), episodes_per_bottle, settings)
    per_bottle = {}
    for bottle in sorted({e["bottle"] for e in episodes}):
        mine = [e for e in episodes if e["bottle"] == bottle]
        per_bottle[str(bottle)] = {
            "honest": int(sum(e["honest_success"] for e in mine)),
            "cap_angle": float(np.mean([e["cap_angle"] for e in mine])),
            "explained": float(np.mean([e["explained_fraction"] for e in mine])),
        }
    return {
        "period_s": settings.period_s,
        "press": settings.press,
        "amplitude": settings.amplitude,
        "honest_success": float(np.mean([e["honest_success"] for e in episodes])),
        "per_bottle": per_bottle,
    }


def best_per_bottle(points: list[dict]) -> dict:
    """Per bottle, the grid point with the most honest successes (ties: the larger mean cap angle)."""
    best = {}
    for bottle in points[0]["per_bottle"]:
        top = max(
            points, key=lambda p: (p["per_bottle"][bottle]["honest"], p["per_bottle"][bottle]["cap_angle"])
        )
        setting = {key: top[key] for key in ("period_s", "press", "amplitude")}
        best[bottle] = setting | top["per_bottle"][bottle]
    return best


def run(
    config: str, press: list, amplitude: list, period_s: list, episodes_per_bottle: int, workers: int
) -> dict:
    started = time.perf_counter()
    grid = [GaitSettings(p, pr, a) for p, pr, a in itertools.product(period_s, press, amplitude)]
    points = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for point in pool.map(score_point, [config] * len(grid), grid, [episodes_per_bottle] * len(grid)):
            points.append(point)
            print(
                f"[{len(points)}/{len(grid)}] {point['period_s']} s, press {point['press']}, amplitude "
                f"{point['amplitude']}: {point['honest_success']:.0%} honest",
                file=sys.stderr,
                flush=True,
            )
    best = best_per_bottle(points)
    return {
        "benchmark": "gait_sweep",
        "config": str(config),
        "backend": load_config(config).env.backend,
        "episodes_per_bottle": episodes_per_bottle,
        "points": points,
        "best_per_bottle": best,
        "bottles_turned_by_some_point": sorted(int(b) for b, v in best.items() if v["honest"] > 0),
        "oracle_honest_success": float(np.mean([v["honest"] / episodes_per_bottle for v in best.values()])),
        "wall_s": round(time.perf_counter() - started, 1),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "config" / "study" / "baseline_mujoco.yaml"))
    default = GAITS["mujoco"]
    parser.add_argument("--press", type=float, nargs="+", default=[default.press])
    parser.add_argument("--amplitude", type=float, nargs="+", default=[default.amplitude])
    parser.add_argument("--period-s", type=float, nargs="+", default=[default.period_s])
    parser.add_argument("--episodes-per-bottle", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    with stdout_for_json_only():
        result = run(
            args.config, args.press, args.amplitude, args.period_s, args.episodes_per_bottle, args.workers
        )
    emit_json(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
