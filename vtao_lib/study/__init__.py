"""The learnability study (benchmarks/study.py): privileged learners, their priors and critics, replay.

Not the paper's RL (that is ``vtao_lib.rl``): these are the designs measured side by side to find one that
learns an honest twist on two cores."""

from vtao_lib.config import DEFAULT_PROFILE

# Every arm inherits this profile: settings added after a run was written are compared at its values.
BASE_PROFILE = DEFAULT_PROFILE.parent / "study" / "baseline.yaml"
