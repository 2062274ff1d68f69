# Study arm "pinch_wrap_holdres_guard_asym_explained_ppo_mujoco": as pinch_wrap_hold_guard_asym_explained_ppo_mujoco
# (stage 2 from the end-to-end wrap arm's stage-1 weights, the left hand on the wrap's scripted hold), with
# the policy's left action added to the hold at 0.1 (0.06 rad of finger target at full action, about 2-6 mm
# at the fingertips, the order of the hold's 4 mm press): can the learner tune the grip to the bottle
# without letting it go? Deviation: the left hand's grasp is a scripted prior in stage 2.
inherit: pinch_wrap_hold_guard_asym_explained_ppo_mujoco.yaml
name: study_pinch_wrap_holdres_guard_asym_explained_ppo_mujoco
learnability:
  left_hold_residual: 0.1
