"""The scripted twist gait under the learnability study's evaluation protocol: the reference line of the
study (a residual policy with a zero residual is this gait).

The 10 seen bottles, ``--episodes-per-bottle`` episodes each, at the study's reset seeds
(``study/learners.EVAL_SEED``), stage 1, the honesty gate unchanged. Prints one JSON object (and writes it
with ``--out``): per-episode summaries, honest and raw success, mean cap angle, per bottle.

    python benchmarks/gait_protocol.py --config config/study/baseline_mujoco.yaml --out FILE.json
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
from bench_common import emit_json, stdout_for_json_only  # noqa: E402

from vtao_lib.config import Config, load_config
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.scripted import GaitSettings, backend_gait
from vtao_lib.study.learners import EVAL_SEED

ROOT = Path(__file__).resolve().parents[1]
SUMMARY_KEYS = (
    "bottle", "cap_angle", "success", "honest_success", "explained_fraction", "max_penetration",
    "max_contact_force",
)  # fmt: skip


def gait_episodes(cfg: Config, episodes_per_bottle: int, settings: GaitSettings | None = None) -> list[dict]:
    """Summaries (``SUMMARY_KEYS``) of the gait's stage-1 episodes on the seen bottles, with ``settings``
    (default: the backend's), at the study's reset seeds."""
    bottles = list(cfg.bottles.seen)
    env = BimanualBottleCapEnv(stage=1, bottles=bottles, obs_keys=("joint_pos",), config=cfg)
    gait = backend_gait(cfg.env, env.episode_length, settings)  # [T, 46]
    episodes = []
    try:
        for bottle in bottles:
            for k in range(episodes_per_bottle):
                env.reset(seed=EVAL_SEED + 100 * bottle + k, options={"bottle": bottle})
                for action in gait:
                    *_, terminated, truncated, info = env.step(action)
                    if terminated or truncated:
                        break
                episodes.append({key: info["episode_summary"][key] for key in SUMMARY_KEYS})
    finally:
        env.close()
    return episodes


def run(config: str, episodes_per_bottle: int) -> dict:
    cfg = load_config(config)
    episodes = gait_episodes(cfg, episodes_per_bottle)
    return {
        "benchmark": "gait_protocol",
        "config": str(config),
        "backend": cfg.env.backend,
        "episodes": len(episodes),
        "honest_success": float(np.mean([e["honest_success"] for e in episodes])),
        "success": float(np.mean([e["success"] for e in episodes])),
        "cap_angle": float(np.mean([e["cap_angle"] for e in episodes])),
        "bottles_honest": sorted({e["bottle"] for e in episodes if e["honest_success"]}),
        "per_episode": episodes,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "config" / "study" / "baseline_mujoco.yaml"))
    parser.add_argument("--episodes-per-bottle", type=int, default=2)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    with stdout_for_json_only():
        result = run(args.config, args.episodes_per_bottle)
    emit_json(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
