# The compendium's workflow: papermill notebooks that call vtao_lib, from config to figures.
#   snakemake --cores 2                                  # config/default.yaml (what `make reproduce` runs)
#   snakemake --cores 2 --configfile config/paper.yaml   # the paper's scale
#   snakemake --cores 2 --configfile config/smoke.yaml   # a tiny end-to-end run
# Inputs (notebooks, config) are read from the workflow's folder; outputs go under the working directory,
# so `--directory DIR` runs the whole workflow elsewhere.
import hashlib
import json
import re
import sys
from pathlib import Path

import yaml

from vtao_lib.config import ConfigError, coerce_strings, config_from_dict, merge_profiles, read_profile, to_dict
from vtao_lib.experiments import TABLE1_METHODS, TABLE2_METHODS, get_variant, pretrain_source

configfile: f"{workflow.basedir}/config/default.yaml"

BASE = Path(workflow.basedir)
PYTHON = sys.executable
PAPERMILL = f"{PYTHON} -m papermill --kernel python3"


def profile_config():
    """The configuration as ``load_config`` resolves it: default.yaml, then each --configfile with its
    ``inherit:`` chain (which Snakemake's own merge ignores), then the --config overrides."""
    data = read_profile(BASE / "config" / "default.yaml")
    for path in workflow.config_settings.configfiles:
        data = merge_profiles(data, read_profile(path))
    return merge_profiles(data, dict(workflow.config_settings.config))


try:
    CFG = config_from_dict(coerce_strings(profile_config()))
except ConfigError as err:
    raise WorkflowError(f"invalid configuration: {err}")
PROFILE = CFG.name
RESOLVED = f"artifacts/config/{PROFILE}.yaml"
ART = f"artifacts/{PROFILE}"  # large outputs of one profile: raw capture, dataset, checkpoints
RESULTS = f"results/{PROFILE}"  # what a profile shows: figures, tables, eval, notebooks, runs (benchmark files)
SHARDS = list(range(CFG.dataset.capture.shards))
DATASET = f"{ART}/dataset/vtao.h5"
# Encoders the configured methods need, each pre-trained once (v1 and v3 use VTA's and VT's).
PRETRAINED = list(dict.fromkeys(pretrain_source(v) for v in CFG.variants if get_variant(v).pretrained))


def pretrain_figures(name):
    """The inspection figures of one pre-trained variant (only the modalities it reconstructs)."""
    return [f"{RESULTS}/figures/pretrain_{name}_{kind}.png" for kind in get_variant(name).figure_kinds]


# RL runs: one per distinct method (v1 and v3 are VTA and VT, trained once) and seed.
RL_ALIASES = {v: pretrain_source(v) for v in CFG.variants if get_variant(v).pretrained and pretrain_source(v) != v}
RL_METHODS = list(dict.fromkeys(RL_ALIASES.get(v, v) for v in CFG.variants))
SEEDS = [int(s) for s in CFG.seeds]
RL_DIR = f"{ART}/rl"
LAST_STAGE = 2 if CFG.rl.stage2_iterations else 1
METHOD_PATTERN = "|".join(re.escape(m) for m in RL_METHODS)


def encoder_of(method):
    """The encoder a method's policy reads ([] for VTA-Scr, Base and Base+Obj)."""
    return [f"{ART}/pretrain/{method}/encoder.pt"] if get_variant(method).pretrained else []


def encoder_arg(wildcards, input):
    return f"--encoder {input.encoder}" if input.encoder else ""


DATASET_FIGURES = [
    f"{RESULTS}/figures/dataset_{name}.png"
    for name in ("frames", "retargeting", "tactile_rates", "object_state", "lengths")
]


def write_resolved_config():
    """The validated, merged configuration as one file the notebooks read; rewritten only on change, and
    only when the workflow runs (``onstart``: a dry run writes nothing)."""
    text = yaml.safe_dump(to_dict(CFG), sort_keys=False)
    path = Path(RESOLVED)
    if path.exists() and path.read_text() == text:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(path)


onstart:
    write_resolved_config()


# Each job's one-line summary on the console once it succeeds: the last line of its log.
DONE = " && printf '%s\\n' \"[{rule}] $(tail -c 600 {log:q} | tr '\\r' '\\n' | grep . | tail -n 1)\""


def fingerprint(*sections):
    """A short hash of the named config sections ("dataset.capture", "seed", ...). Rules take the resolved
    config as a param, not an input, with the fingerprint of what they read beside it: Snakemake reruns a
    job when its params change, so a change to one stage's settings reruns that stage and those after it,
    not the stages before."""
    data = to_dict(CFG)
    picked = {}
    for section in sections:
        node = data
        for key in section.split("."):
            node = node[key]
        picked[section] = node
    return hashlib.sha1(json.dumps(picked, sort_keys=True).encode()).hexdigest()[:12]


rule all:
    input:
        f"{RESULTS}/figures/bottles.png",
        f"{RESULTS}/figures/scene.png",
        f"{RESULTS}/notebooks/00_task_{PROFILE}.ipynb",
        f"{RESULTS}/notebooks/01_dataset_{PROFILE}.ipynb",
        expand(f"{RESULTS}/notebooks/02_pretrain_{{variant}}_{PROFILE}.ipynb", variant=PRETRAINED),
        expand(f"{RESULTS}/notebooks/03_rl_{{method}}_{{seed}}_{PROFILE}.ipynb", method=RL_METHODS, seed=SEEDS),
        f"{RESULTS}/tables/main.md",
        f"{RESULTS}/tables/ablation.md",
        f"{RESULTS}/notebooks/05_report_{PROFILE}.html",


rule task:
    """The bottle set, the ego-centric scene with tactile readouts, rewards along a scripted motion."""
    input:
        nb=BASE / "notebooks/00_task.ipynb",
    output:
        nb=f"{RESULTS}/notebooks/00_task_{PROFILE}.ipynb",
        bottles=f"{RESULTS}/figures/bottles.png",
        scene=f"{RESULTS}/figures/scene.png",
        ego=f"{RESULTS}/figures/ego_views.png",
        rewards=f"{RESULTS}/figures/task_rewards.png",
    params:
        figures_dir=f"{RESULTS}/figures",
        papermill=PAPERMILL,
        config=RESOLVED,
        settings=fingerprint("env", "bottles", "task_figures"),
        image_size=CFG.env.image_size,
    log:
        f"logs/task_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/task_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    shell:
        "{params.papermill} {input.nb} {output.nb} -p config_path {params.config} -p image_size {params.image_size}"
        " -p figures_dir {params.figures_dir} > {log} 2>&1" + DONE


rule capture:
    """One shard of the synthetic human capture (raw streams per trajectory); resumes per trajectory."""
    output:
        manifest=f"{ART}/raw/shard_{{shard}}.json",
    params:
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "dataset.capture"),
        raw_root=lambda wc, output: str(Path(output.manifest).parent),
    log:
        f"logs/capture_{PROFILE}_{{shard}}.log",
    benchmark:
        f"{RESULTS}/runs/capture_{PROFILE}_{{shard}}.tsv"
    threads: 1
    resources:
        mem_mb=3000,
        runtime=120,
    shell:
        "{params.python} -m vtao_lib.data.pipeline capture --config {params.config} --shard {wildcards.shard}"
        " --raw-root {params.raw_root} --manifest {output.manifest} > {log} 2>&1" + DONE


rule process:
    """The paper's processing of one shard: sync, calibration, crop/resize, binarise, retarget."""
    input:
        manifest=f"{ART}/raw/shard_{{shard}}.json",
    output:
        shard=f"{ART}/dataset/shards/shard_{{shard}}.h5",
    params:
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("dataset.processing"),
    log:
        f"logs/process_{PROFILE}_{{shard}}.log",
    benchmark:
        f"{RESULTS}/runs/process_{PROFILE}_{{shard}}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=120,
    shell:
        "{params.python} -m vtao_lib.data.pipeline process --config {params.config}"
        " --manifest {input.manifest} --out {output.shard} > {log} 2>&1" + DONE


rule dataset:
    """All shards into one HDF5 file with a trajectory-level train/validation split."""
    input:
        shards=expand(f"{ART}/dataset/shards/shard_{{shard}}.h5", shard=SHARDS),
    output:
        DATASET,
    params:
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "dataset.processing.validation_fraction"),
    log:
        f"logs/dataset_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/dataset_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        "{params.python} -m vtao_lib.data.pipeline merge --config {params.config} --out {output}"
        " {input.shards} > {log} 2>&1" + DONE


rule dataset_report:
    """Frames with tactile overlays, retargeted robot hands, activation rates, O, lengths, replays."""
    input:
        nb=BASE / "notebooks/01_dataset.ipynb",
        dataset=DATASET,
        manifests=expand(f"{ART}/raw/shard_{{shard}}.json", shard=SHARDS),
    output:
        nb=f"{RESULTS}/notebooks/01_dataset_{PROFILE}.ipynb",
        figures=DATASET_FIGURES,
    params:
        figures_dir=f"{RESULTS}/figures",
        papermill=PAPERMILL,
        config=RESOLVED,
        settings=fingerprint("seed", "dataset", "env", "bottles"),
        raw_root=lambda wc, input: str(Path(input.manifests[0]).parent),
    log:
        f"logs/dataset_report_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/dataset_report_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        "{params.papermill} {input.nb} {output.nb} -p config_path {params.config}"
        " -p dataset_path {input.dataset} -p raw_root {params.raw_root} -p figures_dir {params.figures_dir}"
        " > {log} 2>&1" + DONE


rule pretrain:
    """Masked VTAO pre-training of one variant; resumes from its last epoch's checkpoint."""
    input:
        dataset=DATASET,
    output:
        encoder=f"{ART}/pretrain/{{variant}}/encoder.pt",
        metadata=f"{ART}/pretrain/{{variant}}/metadata.json",
    params:
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "device", "pretrain", "dataset.processing.image_size"),
        out=lambda wc: f"{ART}/pretrain/{wc.variant}",
    wildcard_constraints:
        variant="|".join(PRETRAINED),
    log:
        f"logs/pretrain_{PROFILE}_{{variant}}.log",
    benchmark:
        f"{RESULTS}/runs/pretrain_{PROFILE}_{{variant}}.tsv"
    threads: 1
    resources:
        mem_mb=6000,
        runtime=240,
    shell:
        "{params.python} -m vtao_lib.pretrain --config {params.config} --variant {wildcards.variant}"
        " --dataset {input.dataset} --out {params.out} > {log} 2>&1" + DONE


for _variant in PRETRAINED:

    rule:
        name:
            f"pretrain_report_{_variant}"
        input:
            nb=BASE / "notebooks/02_pretrain.ipynb",
            dataset=DATASET,
            metadata=f"{ART}/pretrain/{_variant}/metadata.json",
        output:
            nb=f"{RESULTS}/notebooks/02_pretrain_{_variant}_{PROFILE}.ipynb",
            figures=pretrain_figures(_variant),
        params:
            papermill=PAPERMILL,
            config=RESOLVED,
            settings=fingerprint("seed", "pretrain", "dataset.processing"),
            variant=_variant,
            run_dir=lambda wc, input: str(Path(input.metadata).parent),
            figures_dir=f"{RESULTS}/figures",
        log:
            f"logs/pretrain_report_{PROFILE}_{_variant}.log",
        benchmark:
            f"{RESULTS}/runs/pretrain_report_{PROFILE}_{_variant}.tsv"
        threads: 1
        resources:
            mem_mb=4000,
            runtime=20,
        shell:
            "{params.papermill} {input.nb} {output.nb} -p variant {params.variant}"
            " -p config_path {params.config} -p dataset_path {input.dataset} -p run_dir {params.run_dir}"
            " -p figures_dir {params.figures_dir} > {log} 2>&1" + DONE


rule rl_stage1:
    """Curriculum stage 1 (bottle fixed, stage-1 rewards) of one method and seed; resumes from checkpoints."""
    input:
        encoder=lambda wc: encoder_of(wc.method),
    output:
        policy=f"{RL_DIR}/{{method}}/{{seed}}/stage1/stage1_final.zip",
    params:
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "rl"),
        out=lambda wc: f"{RL_DIR}/{wc.method}/{wc.seed}",
        encoder=encoder_arg,
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/rl_stage1_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/rl_stage1_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: CFG.rl.n_envs
    resources:
        mem_mb=4000,
        runtime=240,
    shell:
        "{params.python} -m vtao_lib.rl.curriculum --config {params.config} --variant {wildcards.method:q}"
        " --seed {wildcards.seed} --stage 1 --out {params.out:q} {params.encoder} > {log:q} 2>&1" + DONE


rule rl_stage2:
    """Curriculum stage 2 (bottle free, stage-2 rewards) from the stage-1 weights."""
    input:
        encoder=lambda wc: encoder_of(wc.method),
        init=f"{RL_DIR}/{{method}}/{{seed}}/stage1/stage1_final.zip",
    output:
        policy=f"{RL_DIR}/{{method}}/{{seed}}/stage2/stage2_final.zip",
    params:
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "rl"),
        out=lambda wc: f"{RL_DIR}/{wc.method}/{wc.seed}",
        encoder=encoder_arg,
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/rl_stage2_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/rl_stage2_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: CFG.rl.n_envs
    resources:
        mem_mb=4000,
        runtime=480,
    shell:
        "{params.python} -m vtao_lib.rl.curriculum --config {params.config} --variant {wildcards.method:q}"
        " --seed {wildcards.seed} --stage 2 --out {params.out:q} --init {input.init:q} {params.encoder}"
        " > {log:q} 2>&1" + DONE


rule rl_report:
    """Training success, reward terms, honesty and an ego-view rollout strip of one trained method."""
    input:
        nb=BASE / "notebooks/03_rl.ipynb",
        encoder=lambda wc: encoder_of(wc.method),
        policy=f"{RL_DIR}/{{method}}/{{seed}}/stage{LAST_STAGE}/stage{LAST_STAGE}_final.zip",
    output:
        nb=f"{RESULTS}/notebooks/03_rl_{{method}}_{{seed}}_{PROFILE}.ipynb",
        curves=f"{RESULTS}/figures/rl_{{method}}_{{seed}}_curves.png",
    params:
        figures_dir=f"{RESULTS}/figures",
        papermill=PAPERMILL,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "rl"),
        run_dir=lambda wc: f"{RL_DIR}/{wc.method}/{wc.seed}",
        encoder=lambda wc, input: input.encoder[0] if input.encoder else "",
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/rl_report_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/rl_report_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        "{params.papermill} {input.nb} {output.nb:q} -p variant {wildcards.method:q} -p seed {wildcards.seed}"
        " -p config_path {params.config} -p run_dir {params.run_dir:q} -p encoder_path '{params.encoder}'"
        " -p figures_dir {params.figures_dir} > {log:q} 2>&1" + DONE


rule evaluate:
    """10 (default: 2) deterministic manipulations of every seen and unseen bottle, and the robustness rerun."""
    input:
        encoder=lambda wc: encoder_of(wc.method),
        policy=f"{RL_DIR}/{{method}}/{{seed}}/stage{CFG.evaluation.stage}/stage{CFG.evaluation.stage}_final.zip",
    output:
        csv=f"{RESULTS}/eval/{{method}}/{{seed}}.csv",
        run=f"{RESULTS}/eval/{{method}}/{{seed}}.json",
    params:
        python=PYTHON,
        config=RESOLVED,
        settings=fingerprint("seed", "env", "bottles", "evaluation"),
        encoder=encoder_arg,
    wildcard_constraints:
        method=METHOD_PATTERN,
        seed=r"\d+",
    log:
        f"logs/evaluate_{PROFILE}_{{method}}_{{seed}}.log",
    benchmark:
        f"{RESULTS}/runs/evaluate_{PROFILE}_{{method}}_{{seed}}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=120,
    shell:
        "{params.python} -m vtao_lib.evaluate --config {params.config} --variant {wildcards.method:q}"
        " --seed {wildcards.seed} --policy {input.policy:q} {params.encoder} --out {output.csv:q} > {log:q} 2>&1" + DONE


rule report:
    """The paper's tables and figures beside its numbers, rendered to HTML."""
    input:
        nb=BASE / "notebooks/05_report.ipynb",
        evals=expand(f"{RESULTS}/eval/{{method}}/{{seed}}.csv", method=RL_METHODS, seed=SEEDS),
        curves=expand(f"{RL_DIR}/{{method}}/{{seed}}/stage{LAST_STAGE}/stage{LAST_STAGE}_final.zip", method=RL_METHODS, seed=SEEDS),
        pretrain=[f for v in PRETRAINED for f in pretrain_figures(v)],
    output:
        nb=f"{RESULTS}/notebooks/05_report_{PROFILE}.ipynb",
        html=f"{RESULTS}/notebooks/05_report_{PROFILE}.html",
        main=f"{RESULTS}/tables/main.md",
        ablation=f"{RESULTS}/tables/ablation.md",
    params:
        figures_dir=f"{RESULTS}/figures",
        eval_dir=f"{RESULTS}/eval",
        tables=f"{RESULTS}/tables",
        notebooks=f"{RESULTS}/notebooks",
        papermill=PAPERMILL,
        python=PYTHON,
        config=RESOLVED,
        methods=json.dumps(list(dict.fromkeys(TABLE1_METHODS + TABLE2_METHODS))),
        aliases=json.dumps(RL_ALIASES),
        rl_dir=lambda wc, input: str(Path(input.curves[0]).parents[3]),
        html_name=f"05_report_{PROFILE}",
    log:
        f"logs/report_{PROFILE}.log",
    benchmark:
        f"{RESULTS}/runs/report_{PROFILE}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    shell:
        "({params.papermill} {input.nb} {output.nb} -p config_path {params.config} -p eval_dir {params.eval_dir}"
        " -p rl_dir {params.rl_dir} -p figures_dir {params.figures_dir} -p tables_dir {params.tables}"
        " -y '{{methods: {params.methods}, aliases: {params.aliases}}}'"
        " && {params.python} -m jupyter nbconvert --to html {output.nb} --output-dir {params.notebooks}"
        " --output {params.html_name}) > {log} 2>&1" + DONE
