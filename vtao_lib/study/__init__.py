"""The learnability study (benchmarks/study.py): privileged learners, their priors and critics, replay.

Not the paper's RL (that is ``vtao_lib.rl``): these are the designs measured side by side to find one that
learns an honest twist on two cores."""
