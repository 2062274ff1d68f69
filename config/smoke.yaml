# Tiny end-to-end run for CI and a first look: same definitions, minimal budgets.
inherit: default.yaml
name: smoke
env:
  episode_length: 40
  image_size: 64
learnability:
  stage1_timesteps: 256
  stage2_timesteps: 128
  n_envs: 1
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  eval_episodes: 1
  eval_every: 256
task_figures:
  image_sizes: [96, 64]
  scripted_steps: 20
