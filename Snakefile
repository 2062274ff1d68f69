# The compendium's workflow: papermill notebooks that call vtao_lib, from config to figures.
#   snakemake --cores 2                                  # config/default.yaml (what `make reproduce` runs)
#   snakemake --cores 2 --configfile config/paper.yaml   # the paper's scale
#   snakemake --cores 2 --configfile config/smoke.yaml   # a tiny end-to-end run
# Inputs (notebooks, config) are read from the workflow's folder; outputs go under the working directory
# (out/<profile>/ and artifacts/<profile>/), so `--directory DIR` runs the whole workflow elsewhere. The
# committed results/<profile>/ is the record the run ends by comparing itself with (`make record` promotes).
# The rules are in workflow/rules/ (one file per stage, helpers and shared names in common.smk), included
# below; this file stays at the top so that `workflow.basedir` is the repository's root.
from pathlib import Path

configfile: f"{workflow.basedir}/config/default.yaml"

BASE = Path(workflow.basedir)  # the repository's root: default.yaml and the notebooks are read from it


include: "workflow/rules/common.smk"


rule all:
    # Every job's outputs, the intermediate ones too: Snakemake would not rebuild a missing intermediate
    # output (vtao.h5, an encoder) whose consumers are up to date; the run does.
    input:
        expand(f"{ART}/raw/shard_{{shard}}.json", shard=SHARDS),
        expand(f"{ART}/dataset/shards/shard_{{shard}}.h5", shard=SHARDS),
        DATASET,
        expand(f"{ART}/pretrain/{{variant}}/{{name}}", variant=PRETRAINED, name=("encoder.pt", "metadata.json")),
        [expand(path, method=RL_METHODS, seed=SEEDS) for s in range(1, LAST_STAGE + 1) for path in stage_files(s).values()],
        expand(f"{RESULTS}/eval/{{method}}/{{seed}}.{{ext}}", method=RL_METHODS, seed=SEEDS, ext=("csv", "json")),
        f"{RESULTS}/figures/bottles.png",
        f"{RESULTS}/figures/scene.png",
        f"{RESULTS}/notebooks/00_task_{PROFILE}.ipynb",
        f"{RESULTS}/notebooks/01_dataset_{PROFILE}.ipynb",
        expand(f"{RESULTS}/notebooks/02_pretrain_{{variant}}_{PROFILE}.ipynb", variant=PRETRAINED),
        expand(f"{RESULTS}/notebooks/03_rl_{{method}}_{{seed}}_{PROFILE}.ipynb", method=RL_METHODS, seed=SEEDS),
        f"{RESULTS}/tables/main.md",
        f"{RESULTS}/tables/ablation.md",
        f"{RESULTS}/notebooks/05_report_{PROFILE}.html",
        f"{RESULTS}/tables/record_diff.md",


onsuccess:
    # The run's results beside the committed record's: what this run changed, method by method.
    diff = Path(f"{RESULTS}/tables/record_diff.md")
    if diff.exists():
        print(diff.read_text(), end="")


include: "workflow/rules/task.smk"
include: "workflow/rules/dataset.smk"
include: "workflow/rules/pretrain.smk"
include: "workflow/rules/rl.smk"
include: "workflow/rules/evaluate.smk"
include: "workflow/rules/report.smk"
