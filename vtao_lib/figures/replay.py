"""Replay a trained policy, the workflow's or the study's: what each episode did, and a strip of its frames.

    python -m vtao_lib.figures.replay artifacts/default/rl/VTAO/0/stage2/stage2_final.zip \
        --encoder artifacts/default/pretrain/VTAO/encoder.pt --episodes 20 --strip strip.png

``policy`` is a stage's zip written by ``vtao_lib.rl.curriculum`` (a final zip or a checkpoint; its
normaliser beside it with ``rl.normalise``). The method and stage come from the stage's ``state.json``
(``--variant`` / ``--stage`` to choose); ``--config`` is the profile it was trained with (default: the
default profile). Episodes as ``vtao_lib.rl.replay`` plays them; one line each: bottle, steps, cap angle,
explained share, penetration, control-step force, left links on the body, fall, success and honest
success; then the shares. ``--strip`` renders the first episode as a row of head-camera frames;
``--close-up`` the episode of ``--bottle`` (the study's first seed for it) as close-ups of the cap over the
per-substep peaks gate v2 judges (``figures/grip.py``): how a twist grips, frame by frame. ``scripted`` in
place of a policy draws that figure of the profile's scripted twist (``--config``, ``--stage``).

A study run folder of ``benchmarks/study.py`` (or its ``model.zip``; e.g. the committed
``results/benchmarks/learnability/pinch_guard_asym_explained_ppo_mujoco/2/policy``) plays as the study
evaluates it (``vtao_lib.study.committed``): its own configuration and stage from its state.json, the seen
bottles in turn at the study's seeds.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from vtao_lib.config import load_config
from vtao_lib.figures.grip import grip_figure, record_close_up
from vtao_lib.figures.rl import rollout_strip
from vtao_lib.provenance import provenance, require_commit
from vtao_lib.rl.replay import REPLAY_SEED, episode_line, replay
from vtao_lib.rl.rollout import rollout_frames
from vtao_lib.rl.stage_checkpoint import read_state
from vtao_lib.rl.task_design import policy_env
from vtao_lib.rl.trained_policy import load_trained_policy
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.pinch_gait import scripted_actions
from vtao_lib.study.committed import is_study_run, load_study_policy, recorded_stage
from vtao_lib.study.committed import replay as study_replay
from vtao_lib.study.learners import EVAL_SEED, learner_env, policy_action
from vtao_lib.study.learners import rollout_frames as study_frames

STRIP_FRAMES = 8
SCRIPTED = "scripted"  # the policy argument that plays the profile's scripted twist
CLOSE_UP_FRAMES = 6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "policy", type=Path, help="a stage's zip of vtao_lib.rl.curriculum, a study run, or 'scripted'"
    )
    parser.add_argument("--config", type=Path, default=None, help="the profile it was trained with")
    parser.add_argument("--variant", default=None, help="default: the stage's state.json")
    parser.add_argument("--stage", type=int, choices=(1, 2), default=None, help="default: state.json's")
    parser.add_argument("--encoder", type=Path, default=None, help="a pre-trained method's encoder.pt")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--strip", type=Path, default=None, help="PNG of the first episode's frames")
    parser.add_argument("--close-up", type=Path, default=None, help="PNG: close-ups of the cap and the peaks")
    parser.add_argument("--bottle", type=int, default=0, help="the seen bottle of the --close-up episode")
    args = parser.parse_args(argv)
    if args.strip is not None or args.close_up is not None:
        require_commit("vtao_lib.figures.replay")
    if args.episodes < 1:
        parser.error(f"--episodes: expected a positive number, got {args.episodes}")
    if str(args.policy) == SCRIPTED:
        return close_up_scripted(args, parser)
    if is_study_run(args.policy):
        return replay_study_run(args)
    directory = args.policy.parent.parent if args.policy.parent.name == "checkpoints" else args.policy.parent
    state = read_state(directory) or {}
    variant, stage = args.variant or state.get("variant"), args.stage or state.get("stage")
    if variant is None or stage is None:
        parser.error(f"{directory} has no state.json naming the method and stage: give --variant and --stage")
    cfg = load_config(args.config)
    try:
        policy = load_trained_policy(args.policy, cfg, variant, args.encoder)
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))
    summaries = replay(policy, cfg, stage, args.episodes)
    for s in summaries:
        print(episode_line(s))
    honest, raw = (np.mean([s[key] for s in summaries]) for key in ("honest_success", "success"))
    print(f"{variant}, stage {stage}: {len(summaries)} episodes, {honest:.0%} honest, {raw:.0%} raw")
    if args.strip is not None:
        frames = rollout_frames(policy, cfg, stage, STRIP_FRAMES, REPLAY_SEED)
        print(f"frames: {rollout_strip(frames, args.strip, provenance(cfg, 'vtao_lib.figures.replay'))}")
    if args.close_up is not None:
        env = policy_env(cfg, policy.variant, stage, bottles="seen")
        close_up(env, policy.act, cfg, f"{variant}, stage {stage}", args)
    return 0


def close_up_scripted(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """``scripted``: the --close-up of the profile's scripted twist (``sim.pinch_gait.scripted_actions``), the
    comparison a learned twist is looked at beside."""
    if args.close_up is None:
        parser.error("scripted: give --close-up PNG (a scripted twist has no policy to replay)")
    cfg = load_config(args.config)
    stage = args.stage or 1
    env = BimanualBottleCapEnv(stage=stage, obs_keys=("joint_pos",), config=cfg, bottles="seen")
    played = []  # the episode's actions, made once its reset placed the hands

    def act(obs):
        if not played:
            played.extend(scripted_actions(env))
        return played[env.t]

    close_up(env, act, cfg, f"{cfg.name}, scripted, stage {stage}", args)
    return 0


def close_up(env, act, cfg, name: str, args: argparse.Namespace) -> None:
    """The --close-up figure of bottle ``args.bottle``'s episode at the study's first seed for it."""
    seed = EVAL_SEED + 100 * args.bottle
    frames, trace = record_close_up(env, act, CLOSE_UP_FRAMES, seed, {"bottle": args.bottle})
    title = f"{name}, bottle {args.bottle}, seed {seed}"
    path = grip_figure(
        frames, trace, cfg.env.honesty, title, args.close_up, provenance(cfg, "vtao_lib.figures.replay")
    )
    print(f"close-ups: {path}")


def replay_study_run(args: argparse.Namespace) -> int:
    """``main`` for a study run folder: its episodes and shares, and the strip."""
    try:
        model, norm, cfg, inputs = load_study_policy(args.policy, args.config, args.encoder)
    except (ValueError, FileNotFoundError) as err:
        raise SystemExit(f"vtao_lib.figures.replay: {err}") from err
    stage = args.stage or recorded_stage(args.policy)
    summaries = study_replay(model, norm, cfg, stage, args.episodes, inputs)
    for s in summaries:
        print(episode_line(s))
    honest, raw = (np.mean([s[key] for s in summaries]) for key in ("honest_success", "success"))
    print(f"{cfg.name}, stage {stage}: {len(summaries)} episodes, {honest:.0%} honest, {raw:.0%} raw")
    if args.strip is not None:
        frames = study_frames(model, norm, cfg, stage, STRIP_FRAMES, EVAL_SEED, inputs)
        print(f"frames: {rollout_strip(frames, args.strip, provenance(cfg, 'vtao_lib.figures.replay'))}")
    if args.close_up is not None:
        env = learner_env(cfg, stage, bottles=list(cfg.bottles.seen), inputs=inputs)
        close_up(
            env, lambda obs: policy_action(model, norm, obs, inputs), cfg, f"{cfg.name}, stage {stage}", args
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
