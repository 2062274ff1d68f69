# Study arm "residual_warmup_slow_guard_asym_ppo_mujoco": residual_warmup_guard_asym_ppo_mujoco at under a third
# of its learning rate (3e-5) and half its clip (0.1): how slowly must the actor move to keep the
# gait's successes while it learns from them?
inherit: residual_warmup_guard_asym_ppo_mujoco.yaml
name: study_residual_warmup_slow_guard_asym_ppo_mujoco
learnability:
  learning_rate: 0.00003
  clip_range: 0.1
