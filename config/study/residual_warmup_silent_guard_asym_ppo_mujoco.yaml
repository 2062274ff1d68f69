# Study arm "residual_warmup_silent_guard_asym_ppo_mujoco": residual_warmup_guard_asym_ppo_mujoco with an
# eighth of its exploration noise (std e^-4 = 0.018, 0.009 in action units): do training episodes then turn
# the cap as the deterministic gait does, so that PPO learns from successes?
inherit: residual_warmup_guard_asym_ppo_mujoco.yaml
name: study_residual_warmup_silent_guard_asym_ppo_mujoco
learnability:
  log_std_init: -4.0
