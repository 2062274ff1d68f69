# Study arm "residual_lownoise_guard_asym_ppo_mujoco": residual_guard_asym_ppo_mujoco with a third of its
# exploration noise (std e^-2 = 0.135, 0.068 in action units after the 0.5 scale). Its parent's training
# episodes turned the cap 0.8 rad on average against the gait's 3.7 rad alone: the noise, not the learner,
# broke most twists, so the learner saw few of the successes it is to refine.
inherit: residual_guard_asym_ppo_mujoco.yaml
name: study_residual_lownoise_guard_asym_ppo_mujoco
learnability:
  log_std_init: -2.0
