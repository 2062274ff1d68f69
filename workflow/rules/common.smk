# Helpers and names the rules share: the resolved configuration, where outputs go, which encoders and RL
# runs the configured methods need. BASE (the repository's root) is set by the top-level Snakefile.
import hashlib
import json
import os
import re
import shlex
import sys
from pathlib import Path

import yaml

from vtao_lib.config import ConfigError, coerce_strings, config_from_dict, merge_profiles, read_profile, to_dict
from vtao_lib.data.verify import WORKFLOW_COMMAND
from vtao_lib.experiments import TABLE1_METHODS, TABLE2_METHODS, get_variant, pretrain_source
from vtao_lib.jobs.failure_mark import read_mark
from vtao_lib.jobs.processes import watch_run

PYTHON = sys.executable
PAPERMILL = f"{PYTHON} -m vtao_lib.jobs.notebook"  # papermill, the notebook renamed into place on success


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
# What a run shows (figures, tables, eval, notebooks, runs: benchmark files): the run's own folder, never the
# committed record results/<profile>/ (the record of an earlier run, not a cache: `make record` promotes a
# run to it; the run ends by comparing its evaluation with the record's, vtao_lib/eval/record_diff.py).
RESULTS = f"out/{PROFILE}"
RECORD = BASE / "results" / PROFILE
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


def stage_files(stage, prefix=""):
    """Named paths of a curriculum stage's final policy ({method} and {seed} wildcards): its zip and, with
    rl.normalise, the normaliser saved beside it (the stage after it and the evaluation read both)."""
    policy = f"{RL_DIR}/{{method}}/{{seed}}/stage{stage}/stage{stage}_final.zip"
    files = {"policy": policy}
    if CFG.rl.normalise:
        files["normaliser"] = policy.removesuffix(".zip") + ".normaliser.pkl"
    return {prefix + key: path for key, path in files.items()}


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


def workflow_command():
    """The command line that started this run, for the messages of its jobs ("the command that rebuilds
    it"): ``python -m snakemake`` when it was started so."""
    head = [PYTHON, "-m", "snakemake"] if Path(sys.argv[0]).name == "__main__.py" else sys.argv[:1]
    return shlex.join(head + sys.argv[1:])


onstart:
    write_resolved_config()
    os.environ[WORKFLOW_COMMAND] = workflow_command()
    watch_run()  # the jobs stop with this process, whatever stops it (vtao_lib.jobs.processes)


def replaced(outputs):
    """Outputs a job replaces in place (Snakemake's ``update`` flag): Snakemake neither deletes them before
    the job runs nor after it fails (it restores the previous ones), so a failed job leaves the last good
    outputs where they were (the jobs' writers replace each file atomically, ``vtao_lib/atomic.py``)."""
    if isinstance(outputs, dict):
        return {key: replaced(value) for key, value in outputs.items()}
    if isinstance(outputs, list):
        return [update(path) for path in outputs]
    return update(outputs)


def failure_mark(rule):
    """A param that changes each time a job of ``rule`` fails (``vtao_lib.jobs.failure_mark``, kept beside
    the job's log): the restored outputs of a failed job look done, and this makes the next run rerun it."""

    def mark(wildcards):
        log = str(getattr(rules, rule).log[0]).format(**dict(wildcards.items()))
        return read_mark(log)

    return mark


def with_summary(command):
    """The shell command, then one line from its log on the console (``vtao_lib.jobs.console``): once it
    succeeds the log's last line, after the log's name (rule, profile and wildcards); when it fails the
    error the log ends with, and the job fails with the command's exit status."""
    console = "{params.python} -m vtao_lib.jobs.console"
    return (
        f"if {command}; then {console} ok {{log:q}};"
        f" else rc=$?; {console} failed {{log:q}} $rc; exit $rc; fi"
    )


def verified(command, files="{input.dataset}", rule="dataset", shards=False):
    """The shell command after the whole-file check of the dataset files it reads (``vtao_lib.data.verify``,
    its line first in the log); ``command`` appends to ``{log}``. ``rule`` writes the files."""
    check = f"{{params.python}} -m vtao_lib.data.verify {files} --rule {rule}" + (" --shards" * shards)
    return f"{check} > {{log}} 2>&1 && {command}"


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
