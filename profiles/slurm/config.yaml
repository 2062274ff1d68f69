# The same workflow on a SLURM cluster (snakemake-executor-plugin-slurm, pinned in environment.lock):
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
#   snakemake --profile profiles/slurm --configfile config/paper.yaml --dry-run   # lists the jobs
# Per-rule threads, memory and runtime come from the rules (workflow/rules/*.smk); the values here override
# them for the paper's scale. Set slurm_account / slurm_partition to your cluster's (`--default-resources
# slurm_account=...` on the command line also works). Pre-training asks for one GPU (`device: auto` in the
# config then runs it on CUDA); everything else runs on CPUs.
executor: slurm
jobs: 100
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "cpu"
  mem_mb: 4000
  runtime: 60
set-threads:
  rl_stage1: 16                # paper.yaml: 80 envs in subprocess workers
  rl_stage2: 16
  evaluate: 4
set-resources:
  task:
    mem_mb: 4000
    runtime: 30
  capture:
    mem_mb: 4000
    runtime: 120
  process:
    mem_mb: 8000
    runtime: 120
  dataset:
    mem_mb: 8000
    runtime: 60
  pretrain:
    slurm_partition: "gpu"
    slurm_extra: "'--gres=gpu:1'"
    mem_mb: 32000
    runtime: 720               # the paper: about 2 h for 300 epochs on an RTX 3090
  rl_stage1:
    mem_mb: 32000
    runtime: 2880
  rl_stage2:
    mem_mb: 32000
    runtime: 7200              # the paper: about 62 h for both stages
  evaluate:
    mem_mb: 8000
    runtime: 600
  report:
    mem_mb: 8000
    runtime: 60
