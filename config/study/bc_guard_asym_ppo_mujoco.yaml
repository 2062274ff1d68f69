# Study arm "bc_guard_asym_ppo_mujoco": guard_asym_explained_ppo_mujoco started from a policy cloned from the
# scripted gait's honest successes (study/demonstrations.py; DAPG's behaviour-cloning step), then PPO with a
# narrow exploration noise (std 0.2) so that the first updates refine the cloned twist instead of erasing it.
inherit: guard_asym_explained_ppo_mujoco.yaml
name: study_bc_guard_asym_ppo_mujoco
learnability:
  demo_episodes: 60
  demo_epochs: 50
  log_std_init: -1.6
