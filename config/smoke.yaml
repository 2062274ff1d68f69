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
dataset:
  capture:
    trajectories: 2
    shards: 2
    min_duration: 4.0
    max_duration: 4.5
    mean_duration: 4.2
  processing:
    image_size: 64
    validation_fraction: 0.5
pretrain:
  model:
    embed_dim: 32
    depth: 1
    num_heads: 2
    decoder_dim: 32
    decoder_depth: 1
    decoder_heads: 2
  batch_size: 8
  epochs: 2
  frames_per_epoch: 32
rl:
  stage1_iterations: 1
  stage2_iterations: 1
  n_envs: 1
  n_steps: 16
  batch_size: 16
  n_epochs: 1
  checkpoint_every: 1
evaluation:
  episodes_per_bottle: 1
  robustness_episodes_per_bottle: 0
variants: [VTAO, Base]
