# Study arm "pinch_wrap_hold_guard_asym_explained_ppo_mujoco": stage 2 of pinch_wrap_guard_asym_explained_ppo_mujoco
# (from its stage-1 weights) with the left hand's grasp given: the left hand plays the wrap's scripted hold
# (rl/left_hold.py); the policy's right hand learns the twist on the free bottle. Stage 2 of the
# end-to-end arm fell to 0 % as PPO's left hand let the body go; the scripted hold with the scripted pinch
# turns 17 of 20 free caps (README "The left wrap"). Does the learned twist survive a held, free bottle?
# Deviation: the left hand is scripted in stage 2 (the paper learns both hands).
inherit: pinch_wrap_guard_asym_explained_ppo_mujoco.yaml
name: study_pinch_wrap_hold_guard_asym_explained_ppo_mujoco
learnability:
  stage1_arm: pinch_wrap_guard_asym_explained_ppo_mujoco
  left_hold: true
  left_hold_residual: 0.0
