# Study arm "grip_pinch_wrap_hold_ppo_mujoco" (issue 29 §3): stage 2 of grip_pinch_wrap_ppo_mujoco (from its
# stage-1 weights and normaliser), the bottle free, the left hand playing the wrap's scripted hold
# (rl/left_hold.py) as in pinch_wrap_hold_guard_asym_explained_ppo_mujoco; the same skin and gate-v2 signal.
# Deviation: the left hand is scripted in stage 2 (the paper learns both hands).
inherit: grip_pinch_wrap_ppo_mujoco.yaml
name: study_grip_pinch_wrap_hold_ppo_mujoco
learnability:
  stage1_arm: grip_pinch_wrap_ppo_mujoco
  left_hold: true
  left_hold_residual: 0.0
