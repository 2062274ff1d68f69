"""The scripted twist gait under the learnability study's evaluation protocol: the reference line of the
study (a residual policy with a zero residual is this gait).

The 10 seen bottles, ``--episodes-per-bottle`` episodes each, at the study's reset seeds
(``study/learners.EVAL_SEED``), the honesty gate unchanged. Prints one JSON object (and writes it with
``--out``): per-episode summaries, honest and raw success, mean cap angle, per bottle. With ``--stage 2``
(the bottle free) each episode also reports whether and when the bottle fell, and its final tilt and turn
about its own axis: does the gait's left grasp hold the bottle against the twist?

    python benchmarks/gait_protocol.py --config config/study/baseline_mujoco.yaml --out FILE.json

``--substeps-factor N`` runs the physics at N x its rate (the study's robustness check). ``--strip PNG``
also renders 6 frames of the first episode of ``--strip-bottle`` (head camera, with the
tactile readout under each).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np
from bench_common import emit_json, stdout_for_json_only  # noqa: E402
from scipy.spatial.transform import Rotation

from vtao_lib.config import Config, load_config, with_substeps_scaled
from vtao_lib.figures.rl import rollout_strip
from vtao_lib.provenance import provenance
from vtao_lib.rl.rollout import record_frames
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.pinch_gait import scripted_actions
from vtao_lib.sim.scripted import GaitSettings
from vtao_lib.study.learners import EVAL_SEED

ROOT = Path(__file__).resolve().parents[1]
SUMMARY_KEYS = (
    "bottle", "cap_angle", "success", "honest_success", "honest_success_v1", "gate_failures",
    "explained_fraction", "stick_fraction", "max_penetration", "max_contact_force", "max_hand_contact_force",
)  # fmt: skip
STAGE2_KEYS = ("steps", "bottle_fell", "left_links_on_body")


def gait_episodes(
    cfg: Config,
    episodes_per_bottle: int,
    settings: GaitSettings | None = None,
    stage: int = 1,
    summary_keys: tuple[str, ...] | None = SUMMARY_KEYS,
) -> list[dict]:
    """Summaries (``SUMMARY_KEYS``; in stage 2 also ``STAGE2_KEYS`` and the bottle's final tilt and turn
    about its axis, rad) of the scripted twist's episodes on the seen bottles (the fingertip gait with
    ``settings``, default the backend's; the pinch twist under ``env.right_pregrasp: pinch``), at the
    study's reset seeds. ``summary_keys=None``: the whole episode summaries."""
    bottles = list(cfg.bottles.seen)
    env = BimanualBottleCapEnv(stage=stage, bottles=bottles, obs_keys=("joint_pos",), config=cfg)
    keys = None if summary_keys is None else summary_keys + (STAGE2_KEYS if stage == 2 else ())
    episodes = []
    try:
        for bottle in bottles:
            for k in range(episodes_per_bottle):
                env.reset(seed=EVAL_SEED + 100 * bottle + k, options={"bottle": bottle})
                for action in scripted_actions(env, settings):  # [T, 46]
                    *_, terminated, truncated, info = env.step(action)
                    if terminated or truncated:
                        break
                summary = info["episode_summary"]
                episode = dict(summary) if keys is None else {key: summary[key] for key in keys}
                if stage == 2:
                    episode |= _bottle_motion(env)
                episodes.append(episode)
    finally:
        env.close()
    return episodes


def _bottle_motion(env: BimanualBottleCapEnv) -> dict:
    """The bottle's rotation since reset: its tilt (rad, away from upright) and its turn about its axis."""
    _, orn = env.scene.bottle_pose()
    moved = Rotation.from_quat(orn) * Rotation.from_quat(env.scene.initial_bottle_orn).inv()
    axis = Rotation.from_quat(orn).apply([0.0, 0.0, 1.0])  # [3] the bottle's axis, world
    turn = float(moved.as_rotvec() @ axis)
    return {"bottle_tilt": float(np.arccos(np.clip(axis[2], -1.0, 1.0))), "bottle_turn": turn}


STRIP_FRAMES, STRIP_PX = 6, 160


def scripted_strip(cfg: Config, stage: int, bottle: int, path: Path) -> Path:
    """A strip of the scripted motion's first protocol episode on ``bottle``: ``STRIP_FRAMES`` head-camera
    frames, each over its tactile readout."""
    env = BimanualBottleCapEnv(
        stage=stage, bottles=[bottle], obs_keys=("tactile",), config=cfg, image_size=STRIP_PX,
        render_mode="rgb_array",
    )  # fmt: skip
    plan: list[np.ndarray] = []

    def act(_obs: dict) -> np.ndarray:
        if not plan:  # the first step: the episode's motion, planned after its reset
            plan.extend(scripted_actions(env))
        return plan.pop(0)

    frames = record_frames(env, act, STRIP_FRAMES, EVAL_SEED + 100 * bottle)
    return rollout_strip(frames, path, provenance(cfg, "benchmarks/gait_protocol.py"))


def run(config: str, cfg: Config, episodes_per_bottle: int, stage: int, substeps_factor: int) -> dict:
    """The protocol's JSON for ``cfg`` (loaded from ``config``, its physics already ``substeps_factor`` x)."""
    episodes = gait_episodes(cfg, episodes_per_bottle, stage=stage)
    stage2 = {}
    if stage == 2:
        stage2 = {
            "bottle_fell": int(sum(e["bottle_fell"] for e in episodes)),
            "median_steps": float(np.median([e["steps"] for e in episodes])),
            "median_bottle_tilt": float(np.median([e["bottle_tilt"] for e in episodes])),
            "median_abs_bottle_turn": float(np.median([abs(e["bottle_turn"]) for e in episodes])),
            "left_links_on_body": [int(e["left_links_on_body"]) for e in episodes],
        }
    return {
        "benchmark": "gait_protocol",
        "config": str(config),
        "backend": cfg.env.backend,
        "stage": stage,
        "substeps_factor": substeps_factor,
        "episodes": len(episodes),
        "honest_success": float(np.mean([e["honest_success"] for e in episodes])),
        "success": float(np.mean([e["success"] for e in episodes])),
        "cap_angle": float(np.mean([e["cap_angle"] for e in episodes])),
        "bottles_honest": sorted({e["bottle"] for e in episodes if e["honest_success"]}),
        "max_hand_contact_force": float(max(e["max_hand_contact_force"] for e in episodes)),
        **stage2,
        "per_episode": episodes,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=str(ROOT / "config" / "study" / "baseline_mujoco.yaml"))
    parser.add_argument("--episodes-per-bottle", type=int, default=2)
    parser.add_argument("--stage", type=int, choices=(1, 2), default=1)
    parser.add_argument("--out", default=None)
    parser.add_argument("--substeps-factor", type=int, default=1)
    parser.add_argument("--strip", type=Path, default=None, help="PNG of one episode's frames")
    parser.add_argument("--strip-bottle", type=int, default=7)
    args = parser.parse_args()
    cfg = with_substeps_scaled(load_config(args.config), args.substeps_factor)
    with stdout_for_json_only():
        result = run(args.config, cfg, args.episodes_per_bottle, args.stage, args.substeps_factor)
        if args.strip is not None:
            scripted_strip(cfg, args.stage, args.strip_bottle, args.strip)
    emit_json(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
