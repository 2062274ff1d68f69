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

from vtao_lib.figures.replay import replay_study_run
from vtao_lib.provenance import require_commit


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
    return replay_study_run(args)  # the library's replay of a study run: the same lines and strip


if __name__ == "__main__":
    sys.exit(main())
