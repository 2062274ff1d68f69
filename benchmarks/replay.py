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
import sys
from pathlib import Path

import numpy as np

from vtao_lib.figures.rl import rollout_strip
from vtao_lib.provenance import provenance, require_commit
from vtao_lib.rl.replay import episode_line
from vtao_lib.study.committed import load_study_policy, recorded_stage, replay
from vtao_lib.study.learners import (
    EVAL_SEED,
    rollout_frames,
)


def load_policy(path: Path, config: str | None, encoder: Path | None = None):
    """(model, normaliser, config, learner inputs) of a study run folder or of a model zip in one."""
    try:
        return load_study_policy(path, config, encoder)
    except (ValueError, FileNotFoundError) as err:
        raise SystemExit(f"replay: {err}") from err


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
