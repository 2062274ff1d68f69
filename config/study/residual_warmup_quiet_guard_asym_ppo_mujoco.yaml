# Study arm "residual_warmup_quiet_guard_asym_ppo_mujoco": residual_warmup_guard_asym_ppo_mujoco with a third
# of its exploration noise (std e^-3 = 0.05, 0.025 in action units after the 0.5 scale). Its parent kept the
# gait's 65 % for 15k steps and then slid to 50 % while its training episodes, under noise, never once
# turned the cap 4 rad (mean 1.9 rad): PPO improved the noisy policy, not the deterministic one.
inherit: residual_warmup_guard_asym_ppo_mujoco.yaml
name: study_residual_warmup_quiet_guard_asym_ppo_mujoco
learnability:
  log_std_init: -3.0
