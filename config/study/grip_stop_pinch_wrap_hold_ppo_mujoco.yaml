# Study arm "grip_stop_pinch_wrap_hold_ppo_mujoco" (issue 29 §3): stage 2 of grip_stop_pinch_wrap_ppo_mujoco
# (from its final stage-1 weights and normaliser, committed under results/benchmarks/learnability/), the
# bottle free, the left hand playing the wrap's scripted hold (rl/left_hold.py) as in
# grip_pinch_wrap_hold_ppo_mujoco; the same skin, gate-v2 signal and episodes ended at a gate-v2 break (in
# stage 2 the bottle's tilt and shift among its limits).
# Deviation: the left hand is scripted in stage 2 (the paper learns both hands).
inherit: grip_stop_pinch_wrap_ppo_mujoco.yaml
name: study_grip_stop_pinch_wrap_hold_ppo_mujoco
learnability:
  stage1_arm: grip_stop_pinch_wrap_ppo_mujoco
  left_hold: true
  left_hold_residual: 0.0
