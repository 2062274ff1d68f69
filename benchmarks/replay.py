"""Replay a privileged policy of the learnability study: what each episode did, and a strip of its frames.

    python benchmarks/replay.py artifacts/study/honest_sac_mujoco/0 --episodes 20

``policy`` is a run folder of ``benchmarks/study.py`` (``model.zip``, ``vecnormalize.pkl`` and
``state.json``, whose configuration is the run's; settings added since it was written take the value of
the study's base profile, ``config/study/baseline.yaml``) or a model zip beside those files. A run of one
of the paper's methods (``--variant``) replays through its frozen encoder, named by ``--encoder`` when
the method has one. Episodes are deterministic, on the seen bottles in turn at the study's evaluation
seeds; one line each: bottle, steps, cap angle, explained share, penetration, control-step force, success
and honest success. ``--strip``
renders the first episode as a row of head-camera frames. Episodes run in the stage the run was trained in
(``--stage`` to choose).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from stable_baselines3.common.vec_env import VecNormalize

from vtao_lib.config import Config, config_from_dict, load_config, merge_profiles, to_dict
from vtao_lib.figures.rl import rollout_strip
from vtao_lib.provenance import provenance, require_commit
from vtao_lib.rl.learner_inputs import LearnerInputs, learner_inputs
from vtao_lib.rl.learners import load_learner
from vtao_lib.rl.replay import episode_line
from vtao_lib.study import BASE_PROFILE
from vtao_lib.study.learners import (
    EVAL_SEED,
    PRIVILEGED,
    arm_vec_env,
    evaluate_protocol,
    rollout_frames,
)


def load_policy(path: Path, config: str | None, encoder: Path | None = None):
    """(model, normaliser, config, learner inputs) of a study run folder or of a model zip in one."""
    folder = path if path.is_dir() else path.parent
    model_path = path if path.is_file() else folder / "model.zip"
    for needed in (model_path, folder / "vecnormalize.pkl"):
        if not needed.is_file():
            raise SystemExit(f"replay: {needed} is missing (expected a run folder of benchmarks/study.py)")
    identity = {}
    if (folder / "state.json").is_file():
        identity = json.loads((folder / "state.json").read_text())["identity"]
    if config is not None:
        cfg = load_config(config)
    elif identity:
        cfg = config_from_dict(merge_profiles(to_dict(load_config(BASE_PROFILE)), identity["config"]))
    else:
        raise SystemExit(f"replay: no state.json in {folder}; name the run's profile with --config")
    try:
        inputs = learner_inputs(identity.get("variant"), encoder, cfg)
    except (ValueError, FileNotFoundError) as err:
        raise SystemExit(f"replay: {err}") from err
    norm = VecNormalize.load(str(folder / "vecnormalize.pkl"), arm_vec_env(cfg, 1, 1, 0, inputs=inputs))
    norm.training = False
    return load_learner(model_path, cfg.learnability), norm, cfg, inputs


def recorded_stage(path: Path) -> int:
    """The stage a study run folder (or the model zip in one) was trained in: its state.json's, else 1."""
    state = (path if path.is_dir() else path.parent) / "state.json"
    return json.loads(state.read_text())["identity"].get("stage", 1) if state.is_file() else 1


def replay(
    model, norm, cfg: Config, stage: int, episodes: int, inputs: LearnerInputs = PRIVILEGED
) -> list[dict]:
    """Summaries of ``episodes`` deterministic episodes: the study's protocol, bottle after bottle."""
    bottles = list(cfg.bottles.seen)
    per_bottle = -(-episodes // len(bottles))  # ceil
    summaries = evaluate_protocol(model, norm, cfg, stage, bottles, per_bottle, inputs)  # bottle-major
    order = [b * per_bottle + k for k in range(per_bottle) for b in range(len(bottles))]  # bottles in turn
    return [summaries[i] for i in order[:episodes]]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("policy", type=Path, help="run folder of benchmarks/study.py, or its model.zip")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument(
        "--stage", type=int, choices=(1, 2), default=None, help="default: the run's (state.json), else 1"
    )
    parser.add_argument("--config", default=None, help="the run's profile (default: from state.json)")
    parser.add_argument("--strip", type=Path, default=None, help="PNG of the first episode's frames")
    parser.add_argument("--encoder", type=Path, default=None, help="a method's frozen encoder (encoder.pt)")
    args = parser.parse_args(argv)
    if args.strip is not None:
        require_commit("benchmarks/replay.py")
    if args.episodes < 1:
        parser.error(f"--episodes: expected a positive number, got {args.episodes}")
    model, norm, cfg, inputs = load_policy(args.policy, args.config, args.encoder)
    stage = args.stage or recorded_stage(args.policy)
    summaries = replay(model, norm, cfg, stage, args.episodes, inputs)
    for s in summaries:
        print(episode_line(s))
    honest, raw = (np.mean([s[key] for s in summaries]) for key in ("honest_success", "success"))
    print(f"{len(summaries)} episodes: {honest:.0%} honest, {raw:.0%} raw")
    if args.strip is not None:
        frames = rollout_frames(model, norm, cfg, stage, 8, EVAL_SEED, inputs)
        print(f"frames: {rollout_strip(frames, args.strip, provenance(cfg, 'benchmarks/replay.py'))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
