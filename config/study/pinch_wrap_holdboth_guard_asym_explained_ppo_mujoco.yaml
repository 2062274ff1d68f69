# Study arm "pinch_wrap_holdboth_guard_asym_explained_ppo_mujoco": the end-to-end PPO of
# pinch_wrap_guard_asym_explained_ppo_mujoco with the left hand on the wrap's scripted hold in both stages
# (rl/left_hold.py): stage 1 learns the right hand's twist beside the hand that will hold the free
# bottle, so stage 2 meets no left hand it has not seen (stage 2 from the end-to-end arm's weights met the
# hold's joint positions for the first time, and twisted 0.35 rad at 0 steps).
# Deviation: the left hand is scripted in both stages (the paper learns both hands).
inherit: pinch_wrap_guard_asym_explained_ppo_mujoco.yaml
name: study_pinch_wrap_holdboth_guard_asym_explained_ppo_mujoco
learnability:
  left_hold: true
  left_hold_stage1: true
  left_hold_residual: 0.0
