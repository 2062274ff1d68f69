# Workflow profile picked up by Snakemake automatically: a laptop-class machine.
cores: 2
printshellcmds: true
rerun-incomplete: true
