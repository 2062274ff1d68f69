"""Replay a privileged policy of the learnability study: what each episode did, and a strip of its frames.

    python benchmarks/replay.py artifacts/study/honest_sac_mujoco/0 --episodes 20

The same command as ``python -m vtao_lib.figures.replay`` (one parser, one replay): ``policy`` is a run
folder of ``benchmarks/study.py`` (``model.zip``, ``vecnormalize.pkl`` and ``state.json``, whose
configuration is the run's; settings added since it was written take the value of the study's base
profile, ``config/study/baseline.yaml``) or a model zip beside those files. A run of one of the paper's
methods (``--variant``) replays through its frozen encoder, named by ``--encoder`` when the method has one.
Episodes are deterministic, on the seen bottles in turn at the study's evaluation seeds; one line each:
bottle, steps, cap angle, explained share, penetration, control-step force, success and honest success.
``--strip`` renders the first episode as a row of head-camera frames, ``--close-up`` one episode as
close-ups of the cap. Episodes run in the stage the run was trained in (``--stage`` to choose).
"""

from __future__ import annotations

import sys

from vtao_lib.figures.replay import main

if __name__ == "__main__":
    sys.exit(main())
