"""A study run's policy loaded as it was trained: its model, normaliser, configuration and learner inputs.

A run folder of ``benchmarks/study.py`` holds ``model.zip``, ``vecnormalize.pkl`` and ``state.json``, whose
identity records the run's configuration (settings added since it was written take the value of the study's
base profile, ``config/study/baseline.yaml``), its method (``variant``, None for the privileged learner)
and its stage.
"""

from __future__ import annotations

import json
from pathlib import Path

from stable_baselines3.common.vec_env import VecNormalize

from vtao_lib.config import Config, config_from_dict, load_config, merge_profiles, to_dict
from vtao_lib.rl.learner_inputs import LearnerInputs, learner_inputs
from vtao_lib.rl.learners import load_learner
from vtao_lib.study import BASE_PROFILE
from vtao_lib.study.learners import PRIVILEGED, arm_vec_env, evaluate_protocol


def is_study_run(path: Path) -> bool:
    """Whether ``path`` (a folder, or a model zip in one) is a study run: a state.json with an identity."""
    state = (path if path.is_dir() else path.parent) / "state.json"
    return state.is_file() and "identity" in json.loads(state.read_text())


def load_study_policy(path: Path, config: str | Path | None, encoder: Path | None = None):
    """(model, normaliser, config, learner inputs) of a study run folder or of a model zip in one; ValueError
    naming what is missing."""
    folder = path if path.is_dir() else path.parent
    model_path = path if path.is_file() else folder / "model.zip"
    for needed in (model_path, folder / "vecnormalize.pkl"):
        if not needed.is_file():
            raise ValueError(f"{needed} is missing (expected a run folder of benchmarks/study.py)")
    identity = {}
    if (folder / "state.json").is_file():
        identity = json.loads((folder / "state.json").read_text())["identity"]
    if config is not None:
        cfg = load_config(config)
    elif identity:
        cfg = config_from_dict(merge_profiles(to_dict(load_config(BASE_PROFILE)), identity["config"]))
    else:
        raise ValueError(f"no state.json in {folder}; name the run's profile with --config")
    inputs = learner_inputs(identity.get("variant"), encoder, cfg)
    norm = VecNormalize.load(str(folder / "vecnormalize.pkl"), arm_vec_env(cfg, 1, 1, 0, inputs=inputs))
    norm.training = False
    return load_learner(model_path, cfg.learnability), norm, cfg, inputs


def recorded_stage(path: Path) -> int:
    """The stage a study run folder (or the model zip in one) was trained in: its state.json's, else 1."""
    state = (path if path.is_dir() else path.parent) / "state.json"
    return json.loads(state.read_text())["identity"].get("stage", 1) if state.is_file() else 1


def replay(
    model, norm, cfg: Config, stage: int, episodes: int, inputs: LearnerInputs = PRIVILEGED
) -> list[dict]:
    """Summaries of ``episodes`` deterministic episodes: the study's protocol, bottle after bottle."""
    bottles = list(cfg.bottles.seen)
    per_bottle = -(-episodes // len(bottles))  # ceil
    summaries = evaluate_protocol(model, norm, cfg, stage, bottles, per_bottle, inputs)  # bottle-major
    order = [b * per_bottle + k for k in range(per_bottle) for b in range(len(bottles))]  # bottles in turn
    return [summaries[i] for i in order[:episodes]]
