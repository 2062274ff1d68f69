# Study arm "baseline": the design the study started from (PyBullet, PPO with the learnability settings,
# absolute targets, 15 Hz, fingertip and palm pre-grasps, the paper's rewards), one env per arm so that two
# arms share the two cores. Every arm inherits it; the env settings the default profile took from the study's
# winner are pinned here at their earlier values, so each arm keeps the definition it was run with.
inherit: ../default.yaml
name: study_baseline
env:
  backend: pybullet
  right_pregrasp: fingertips
  left_pregrasp: palm
  reward:
    left_target_offset_y: -0.06
  training_signal:
    pay_explained_only: false
    guard_weight: 0.0
learnability:
  n_envs: 1
  n_steps: 1024
  batch_size: 256
  eval_every: 15000
rl:
  left_hold: false              # the curriculum's stage-2 hold needs the wrap; arms use learnability.left_hold
