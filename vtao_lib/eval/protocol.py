"""The evaluation protocol (paper, Experiments A): the final stage-2 policy, deterministic actions,
``episodes_per_bottle`` manipulations of each of the 10 seen and 5 unseen bottles, success = cap angle
> 4 rad; and the same again with the physics substeps multiplied (the robustness check: a result that
lives on solver artefacts does not survive a finer step).

One CSV row per episode (the contract of ``vtao_lib.eval.stats``): method, seed, bottle, split, episode,
substeps_factor, cap_angle, explained_fraction, max_penetration, max_contact_force, success (the paper's
definition), honest_success (gate v2: every per-substep check of ``sim/honesty.py`` kept), then gate v2's
quantities and failed checks and gate v1's verdict (``stats.EPISODE_COLUMNS``).
Episode e of bottle b resets with seed ``1_000_000 + 10_000 * seed + 100 * b + e``, so
every method meets the same initial states, and none of the training resets. The policy acts as it was
trained (``rl/trained_policy.py``: its encoder and normaliser) in the env of its design
(``rl/task_design.py``: with ``rl.left_hold`` the stage-2 left hand plays the scripted hold here too).

    python -m vtao_lib.eval.protocol --config CFG --variant NAME --seed S --policy STAGE2.zip --out CSV
        [--encoder encoder.pt] [--bottles FOLDER] [--workers N]

Beside the CSV, ``<seed>.json`` records the run for the report: profile, commit, time, the physics errors
(``sim/physics_bounds.py``; each is an episode without success) and, per substeps factor, the episodes and
their distinct starts (bottle and initial joint state: every seed must start its own episode; the finer-step
run replays the first episodes' seeds, so its starts are theirs). The episodes run on
``evaluation.workers`` processes (a group of one bottle's episodes at a time, the finer-step groups first),
with the same rows in the same order as on one.
``--bottles FOLDER`` evaluates on the user's bottles instead (``assets.bottles.load_bottle_folder``: one
subfolder of body and cap meshes per bottle), split "user", ids after the procedural set's in name order.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import multiprocessing
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from vtao_lib.assets.bottles import Bottle, load_bottle_folder
from vtao_lib.atomic import write_atomic
from vtao_lib.cli import method_parser
from vtao_lib.config import Config, load_config, with_substeps_scaled
from vtao_lib.eval.stats import EPISODE_COLUMNS
from vtao_lib.experiments import get_variant
from vtao_lib.provenance import require_commit, run_commit
from vtao_lib.rl.task_design import policy_env
from vtao_lib.rl.trained_policy import TrainedPolicy, load_trained_policy

COLUMNS = EPISODE_COLUMNS  # the contract of vtao_lib.eval.stats
EVAL_SEED_BASE = 1_000_000


def episode_seed(seed: int, bottle: int, episode: int) -> int:
    return EVAL_SEED_BASE + 10_000 * seed + 100 * bottle + episode


def start_digest(state) -> str:
    """A digest of an episode's start (the env's reset ``start_state``, 54 floats): equal starts, equal
    digests."""
    return hashlib.sha1(np.ascontiguousarray(state, dtype=np.float64).tobytes()).hexdigest()[:16]


def run_episode(env, policy: TrainedPolicy, reset_seed: int, bottle: int) -> dict:
    """One deterministic episode; returns the env's episode summary and its start's digest ("start")."""
    obs, info = env.reset(seed=reset_seed, options={"bottle": bottle})
    start = start_digest(info["start_state"])
    while True:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        if terminated or truncated:
            return {**info["episode_summary"], "start": start}


@dataclass(frozen=True)
class Group:
    """The episodes of one bottle at one substeps factor: the unit the evaluation's workers share."""

    factor: int
    split: str
    bottle: int
    episodes: int


def evaluation_groups(cfg: Config, user_bottles: list[Bottle] | None = None) -> list[Group]:
    """Every group of the protocol in order: the seen then unseen bottles (or the user's, numbered after
    the procedural set as the env numbers them) at factor 1, then again at the robustness factor."""
    ev = cfg.evaluation
    if user_bottles:
        first = cfg.bottles.count
        splits = {"user": list(range(first, first + len(user_bottles)))}
    else:
        splits = {"seen": list(cfg.bottles.seen), "unseen": list(cfg.bottles.unseen)}
    runs = [(1, ev.episodes_per_bottle), (ev.robustness_substeps_factor, ev.robustness_episodes_per_bottle)]
    return [
        Group(factor, split, bottle, episodes)
        for factor, episodes in runs
        if episodes
        for split, bottles in splits.items()
        for bottle in bottles
    ]


class GroupRunner:
    """One policy and its envs (one per substeps factor, built on first use): plays groups of episodes."""

    def __init__(self, cfg: Config, variant: str, seed: int, policy_path, encoder_path, user_bottles):
        self.cfg, self.seed, self.user_bottles = cfg, seed, user_bottles
        self.name = get_variant(variant).name
        self.policy = load_trained_policy(policy_path, cfg, self.name, encoder_path)
        self.envs: dict[int, object] = {}

    def env(self, factor: int):
        if factor not in self.envs:
            cfg = self.cfg if factor == 1 else with_substeps_scaled(self.cfg, factor)
            ev, bottles = self.cfg.evaluation, self.cfg.bottles
            selection = list(self.user_bottles) if self.user_bottles else [*bottles.seen, *bottles.unseen]
            self.envs[factor] = policy_env(cfg, self.name, ev.stage, bottles=selection)
        return self.envs[factor]

    def run(self, group: Group) -> tuple[list[dict], str]:
        """The group's rows (:data:`COLUMNS`, then the episode's ``start`` digest and ``physics_error``) and
        its progress line."""
        start, env, rows = time.perf_counter(), self.env(group.factor), []
        for e in range(group.episodes):
            summary = run_episode(env, self.policy, episode_seed(self.seed, group.bottle, e), group.bottle)
            rows.append(
                {
                    "method": self.name, "seed": self.seed, "bottle": group.bottle, "split": group.split,
                    "episode": e, "substeps_factor": group.factor, **{k: summary[k] for k in COLUMNS[6:]},
                    "start": summary["start"], "physics_error": summary["physics_error"],
                }
            )  # fmt: skip
        wins = sum(r["honest_success"] for r in rows)
        line = (
            f"{self.name} seed {self.seed} x{group.factor} substeps, bottle {group.bottle} ({group.split}): "
            f"{wins}/{group.episodes} honest successes, {time.perf_counter() - start:.1f} s"
        )
        return rows, line

    def close(self) -> None:
        for env in self.envs.values():
            env.close()
        self.envs.clear()


_WORKER: GroupRunner | None = None  # the runner of an evaluation worker process


def _start_worker(*runner_args) -> None:
    global _WORKER
    torch.set_num_threads(1)  # one core a worker
    _WORKER = GroupRunner(*runner_args)


def _run_in_worker(group: Group) -> tuple[list[dict], str]:
    return _WORKER.run(group)


def evaluate_policy(
    cfg: Config,
    variant: str,
    seed: int,
    policy_path: str | Path,
    encoder_path: str | Path | None = None,
    log=print,
    user_bottles: list[Bottle] | None = None,
) -> list[dict]:
    """Every evaluation episode of one trained policy, as :meth:`GroupRunner.run`'s rows (on ``user_bottles``
    instead of the seen and unseen sets when given), in :func:`evaluation_groups` order whatever the
    number of ``evaluation.workers``: each episode's start and actions depend on its seed alone."""
    groups = evaluation_groups(cfg, user_bottles)
    runner_args = (cfg, variant, seed, policy_path, encoder_path, user_bottles)
    workers = min(cfg.evaluation.workers, len(groups))
    if workers <= 1:
        runner, results = GroupRunner(*runner_args), []
        try:
            for group in groups:
                results.append(runner.run(group))
                log(results[-1][1])
        finally:
            runner.close()
        return [row for rows, _ in results for row in rows]
    # The costliest groups first (a finer step costs its factor), each to the first free worker.
    order = sorted(range(len(groups)), key=lambda i: -groups[i].factor * groups[i].episodes)
    context = multiprocessing.get_context("spawn")  # a fresh process: no inherited threads or GL context
    with ProcessPoolExecutor(workers, context, initializer=_start_worker, initargs=runner_args) as pool:
        futures = {pool.submit(_run_in_worker, groups[i]): i for i in order}
        done: dict[int, list[dict]] = {}
        for future in as_completed(futures):
            rows, line = future.result()
            done[futures[future]] = rows
            log(line)
    return [row for i in range(len(groups)) for row in done[i]]


def run_record(path: str | Path) -> Path:
    """The sidecar of an evaluation CSV: ``<stem>.json`` beside it, naming the run (commit, time)."""
    return Path(path).with_suffix(".json")


def start_counts(rows: list[dict]) -> dict[str, dict[str, int]]:
    """Per substeps factor (as a string): its episodes and their distinct starts (bottle and start digest)."""
    starts: dict[str, list[tuple]] = {}
    for row in rows:
        starts.setdefault(str(row["substeps_factor"]), []).append((row["bottle"], row["start"]))
    return {f: {"episodes": len(pairs), "distinct_starts": len(set(pairs))} for f, pairs in starts.items()}


def write_rows(rows: list[dict], path: str | Path, cfg: Config | None = None) -> Path:
    """The rows' :data:`COLUMNS` as a CSV, written to a temporary file and renamed; with ``cfg``, then its run
    record (profile, commit, UTC time: the report says which run each method's numbers come from; the
    physics errors and the distinct starts, from the rows' ``physics_error`` and ``start``)."""

    def write(f) -> None:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(row[k]) for k in COLUMNS})

    written = write_atomic(path, write, binary=False)
    if cfg is not None:
        record = {
            "profile": cfg.name,
            "commit": run_commit(),
            "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "episodes": len(rows),
            "physics_errors": sum(bool(row["physics_error"]) for row in rows),
            "substeps_factors": start_counts(rows),
            "gate": gate_record(rows, cfg.env.honesty),
        }
        write_atomic(run_record(path), lambda f: f.write(json.dumps(record, indent=2) + "\n"), binary=False)
    return written


def gate_record(rows: list[dict], limits) -> dict:
    """The run record's gate entry: successes under the paper's definition, gate v1 and gate v2, how often
    each of gate v2's checks failed a success, and the limits it judged by."""
    successes = [row for row in rows if row["success"]]
    failed = Counter(name for row in successes for name in row["gate_failures"])
    return {
        "successes": len(successes),
        "honest_successes_v1": sum(bool(row["honest_success_v1"]) for row in rows),
        "honest_successes": sum(bool(row["honest_success"]) for row in rows),
        "failed_checks_of_successes": dict(failed.most_common()),
        "limits": dataclasses.asdict(limits),
    }


def _csv_value(value):
    """A CSV cell: booleans as 0 and 1, a tuple of names (``gate_failures``) ";"-separated."""
    if isinstance(value, tuple):
        return ";".join(value)
    return int(value) if isinstance(value, (bool, np.bool_)) else value


def main(argv: list[str] | None = None) -> None:
    parser = method_parser(__doc__, seed=True)
    parser.add_argument("--policy", type=Path, required=True, help="the final PPO zip of the evaluated stage")
    parser.add_argument("--encoder", type=Path, default=None)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--bottles", type=Path, default=None, help="a folder of user bottles to evaluate on")
    parser.add_argument(
        "--workers", type=int, default=None, help="processes (default: evaluation.workers; the job's threads)"
    )
    args = parser.parse_args(argv)
    require_commit("vtao_lib.eval.protocol")
    cfg = load_config(args.config)
    if args.workers is not None:
        if args.workers < 1:
            parser.error(f"--workers: expected at least 1, got {args.workers}")
        cfg = dataclasses.replace(cfg, evaluation=dataclasses.replace(cfg.evaluation, workers=args.workers))
    if cfg.rl.threads:
        torch.set_num_threads(cfg.rl.threads)
    user = load_bottle_folder(args.bottles) if args.bottles else None
    rows = evaluate_policy(cfg, args.variant, args.seed, args.policy, args.encoder, user_bottles=user)
    write_rows(rows, args.out, cfg)
    print(f"wrote {args.out}: {len(rows)} episodes", flush=True)


if __name__ == "__main__":
    main()
