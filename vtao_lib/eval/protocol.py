"""The evaluation protocol (paper, Experiments A): the final stage-2 policy, deterministic actions,
``episodes_per_bottle`` manipulations of each of the 10 seen and 5 unseen bottles, success = cap angle
> 4 rad; and the same again with the physics substeps multiplied (the robustness check: a result that
lives on solver artefacts does not survive a finer step).

One CSV row per episode (the contract of ``vtao_lib.eval.stats``): method, seed, bottle, split, episode,
substeps_factor, cap_angle, explained_fraction, max_penetration, max_contact_force, success (the paper's
definition) and honest_success (also >= 80 % of the rotation explained, penetration < 5 mm, contact
force < 20 N). Episode e of bottle b resets with seed ``1_000_000 + 10_000 * seed + 100 * b + e``, so
every method meets the same initial states, and none of the training resets. The policy acts as it was
trained (``rl/trained_policy.py``: its encoder and normaliser) in the env of its design
(``rl/task_design.py``: with ``rl.left_hold`` the stage-2 left hand plays the scripted hold here too).

    python -m vtao_lib.eval.protocol --config CFG --variant NAME --seed S --policy STAGE2.zip --out CSV
        [--encoder encoder.pt] [--bottles FOLDER]

Beside the CSV, ``<seed>.json`` records the run (profile, commit, time) for the report.
``--bottles FOLDER`` evaluates on the user's bottles instead (``assets.bottles.load_bottle_folder``: one
subfolder of body and cap meshes per bottle), split "user", ids after the procedural set's in name order.
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np
import torch

from vtao_lib.assets.bottles import Bottle, load_bottle_folder
from vtao_lib.atomic import write_atomic
from vtao_lib.cli import method_parser
from vtao_lib.config import Config, load_config, with_substeps_scaled
from vtao_lib.eval.stats import EPISODE_COLUMNS
from vtao_lib.experiments import get_variant
from vtao_lib.provenance import git_commit
from vtao_lib.rl.task_design import policy_env
from vtao_lib.rl.trained_policy import TrainedPolicy, load_trained_policy

COLUMNS = EPISODE_COLUMNS  # the contract of vtao_lib.eval.stats
EVAL_SEED_BASE = 1_000_000


def episode_seed(seed: int, bottle: int, episode: int) -> int:
    return EVAL_SEED_BASE + 10_000 * seed + 100 * bottle + episode


def run_episode(env, policy: TrainedPolicy, reset_seed: int, bottle: int) -> dict:
    """One deterministic episode; returns the env's episode summary."""
    obs, _ = env.reset(seed=reset_seed, options={"bottle": bottle})
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        if terminated or truncated:
            return info["episode_summary"]


def evaluate_policy(
    cfg: Config,
    variant: str,
    seed: int,
    policy_path: str | Path,
    encoder_path: str | Path | None = None,
    log=print,
    user_bottles: list[Bottle] | None = None,
) -> list[dict]:
    """Every evaluation episode of one trained policy, as rows of :data:`COLUMNS` (on ``user_bottles``
    instead of the seen and unseen sets when given)."""
    name = get_variant(variant).name
    policy = load_trained_policy(policy_path, cfg, name, encoder_path)
    ev = cfg.evaluation
    runs = [(1, ev.episodes_per_bottle), (ev.robustness_substeps_factor, ev.robustness_episodes_per_bottle)]
    selection = list(user_bottles) if user_bottles else [*cfg.bottles.seen, *cfg.bottles.unseen]
    rows = []
    for factor, episodes in runs:
        if episodes == 0:
            continue
        env_cfg = cfg if factor == 1 else with_substeps_scaled(cfg, factor)
        env = policy_env(env_cfg, name, ev.stage, bottles=selection)
        # The env numbers user bottles after the procedural set: their split is the ids it gives them.
        splits = (
            {"user": env.unwrapped.bottle_ids}
            if user_bottles
            else {"seen": cfg.bottles.seen, "unseen": cfg.bottles.unseen}
        )
        try:
            for split, bottles in splits.items():
                for bottle in bottles:
                    start = time.perf_counter()
                    for e in range(episodes):
                        summary = run_episode(env, policy, episode_seed(seed, bottle, e), bottle)
                        rows.append(
                            {
                                "method": name, "seed": seed, "bottle": bottle, "split": split, "episode": e,
                                "substeps_factor": factor,
                                **{k: summary[k] for k in COLUMNS[6:]},
                            }
                        )  # fmt: skip
                    wins = sum(r["honest_success"] for r in rows[-episodes:])
                    log(
                        f"{name} seed {seed} x{factor} substeps, bottle {bottle} ({split}): "
                        f"{wins}/{episodes} honest successes, {time.perf_counter() - start:.1f} s"
                    )
        finally:
            env.close()
    return rows


def run_record(path: str | Path) -> Path:
    """The sidecar of an evaluation CSV: ``<stem>.json`` beside it, naming the run (commit, time)."""
    return Path(path).with_suffix(".json")


def write_rows(rows: list[dict], path: str | Path, cfg: Config | None = None) -> Path:
    """The rows as a CSV, written to a temporary file and renamed; with ``cfg``, then its run record
    (profile, commit, UTC time: the report says which run each method's numbers come from)."""

    def write(f) -> None:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (int(v) if isinstance(v, (bool, np.bool_)) else v) for k, v in row.items()})

    written = write_atomic(path, write, binary=False)
    if cfg is not None:
        record = {
            "profile": cfg.name,
            "commit": git_commit(),
            "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "episodes": len(rows),
        }
        write_atomic(run_record(path), lambda f: f.write(json.dumps(record, indent=2) + "\n"), binary=False)
    return written


def main(argv: list[str] | None = None) -> None:
    parser = method_parser(__doc__, seed=True)
    parser.add_argument("--policy", type=Path, required=True, help="the final PPO zip of the evaluated stage")
    parser.add_argument("--encoder", type=Path, default=None)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--bottles", type=Path, default=None, help="a folder of user bottles to evaluate on")
    args = parser.parse_args(argv)
    cfg = load_config(args.config)
    if cfg.rl.threads:
        torch.set_num_threads(cfg.rl.threads)
    user = load_bottle_folder(args.bottles) if args.bottles else None
    rows = evaluate_policy(cfg, args.variant, args.seed, args.policy, args.encoder, user_bottles=user)
    write_rows(rows, args.out, cfg)
    print(f"wrote {args.out}: {len(rows)} episodes", flush=True)


if __name__ == "__main__":
    main()
