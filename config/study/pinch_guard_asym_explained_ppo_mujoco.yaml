# Study arm "pinch_guard_asym_explained_ppo_mujoco": the end-to-end PPO of guard_asym_explained_ppo_mujoco
# (every joint of both hands, absolute targets; guard penalty, paid for explained rotation, asymmetric
# critic) started from the right pinch pre-grasp (env.right_pregrasp: pinch), whose scripted twist is 20 of
# 20 honest on both backends. From the fingertip pre-grasp that learner turned no cap in 40 minutes
# (0.05 rad, 67k steps): does the pinch's geometry put an honest twist within reach of exploration?
inherit: guard_asym_explained_ppo_mujoco.yaml
name: study_pinch_guard_asym_explained_ppo_mujoco
env:
  right_pregrasp: pinch
