# The same workflow on a SLURM cluster (snakemake-executor-plugin-slurm, pinned in environment.lock):
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
# Per-rule resources come from each rule's `threads`/`resources`; these are defaults and overrides.
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "cpu"
  mem_mb: 4000
  runtime: 60
set-resources:
  task:
    mem_mb: 4000
    runtime: 30
