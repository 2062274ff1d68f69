# An overnight run on a workstation (16 cores, one GPU for pre-training): the same definitions, budgets
# between the default CPU scale and the paper's. Run with
#   snakemake --cores 16 --configfile config/long.yaml
inherit: default.yaml
name: long
dataset:
  capture:
    trajectories: 216          # the paper's count
    shards: 16
pretrain:
  model:
    embed_dim: 192
    depth: 6
    num_heads: 6
    decoder_dim: 128
    decoder_depth: 4
    decoder_heads: 4
  epochs: 60
  frames_per_epoch: 0          # every frame every epoch
  batch_size: 64
  threads: 0
rl:
  stage1_iterations: 300
  stage2_iterations: 600
  n_envs: 8
  n_steps: 64
  batch_size: 256
  threads: 0
evaluation:
  episodes_per_bottle: 10
  robustness_episodes_per_bottle: 3
seeds: [0, 1, 2]
