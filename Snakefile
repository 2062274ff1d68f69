# The compendium's workflow: papermill notebooks that call vtao_lib, from config to figures.
#   snakemake --cores 2                                  # config/default.yaml (what `make reproduce` runs)
#   snakemake --cores 2 --configfile config/paper.yaml   # the paper's scale
#   snakemake --cores 2 --configfile config/smoke.yaml   # a tiny end-to-end run
# Inputs (notebooks, config) are read from the workflow's folder; outputs go under the working directory,
# so `--directory DIR` runs the whole workflow elsewhere.
import sys
from pathlib import Path

import yaml

from vtao_lib.config import ConfigError, config_from_dict, to_dict

configfile: f"{workflow.basedir}/config/default.yaml"

BASE = Path(workflow.basedir)
PAPERMILL = f"{sys.executable} -m papermill --kernel python3"
try:
    CFG = config_from_dict(config)
except ConfigError as err:
    raise WorkflowError(f"invalid configuration: {err}")
PROFILE = CFG.name
RESOLVED = f"artifacts/config/{PROFILE}.yaml"


def write_resolved_config():
    """The validated, merged configuration as one file the notebooks read; rewritten only on change."""
    text = yaml.safe_dump(to_dict(CFG), sort_keys=False)
    path = Path(RESOLVED)
    if path.exists() and path.read_text() == text:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(path)


write_resolved_config()


rule all:
    input:
        "results/figures/bottles.png",
        "results/figures/scene.png",
        f"results/notebooks/00_task_{PROFILE}.ipynb",


rule task:
    """The bottle set, the ego-centric scene with tactile readouts, rewards along a scripted motion."""
    input:
        nb=BASE / "notebooks/00_task.ipynb",
        config=RESOLVED,
    output:
        nb=f"results/notebooks/00_task_{PROFILE}.ipynb",
        bottles="results/figures/bottles.png",
        scene="results/figures/scene.png",
        ego="results/figures/ego_views.png",
        rewards="results/figures/task_rewards.png",
    params:
        papermill=PAPERMILL,
        image_size=CFG.env.image_size,
    log:
        f"logs/task_{PROFILE}.log",
    benchmark:
        f"benchmarks/runs/task_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    shell:
        "{params.papermill} {input.nb} {output.nb} -p config_path {input.config} -p image_size {params.image_size}"
        " -p figures_dir results/figures > {log} 2>&1"
