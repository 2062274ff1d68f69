"""The workflow's jobs as processes: what a finished job prints on the console (``console``), which
processes belong to a run and stopping them (``processes``), the watchdog that stops them when Snakemake
ends (``watchdog``) and ``make unlock``'s check for survivors (``survivors``)."""
