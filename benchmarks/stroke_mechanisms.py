"""Where a learned stroke's impulses come from (issue 29 §1): per-substep forensics of MuJoCo episodes.

Replays episodes (the committed stage-1 pinch policy of the study, and the scripted pinch twist beside it)
and, after every physics substep, reads the engine's own quantities at the events gate v2 rejects:

* **fast joints** (a hand joint past ``JOINT_EVENT`` = 2x the motors' speed): which joint, whether it sat at
  an end of its range (``LIMIT_BAND``), and which
  generalized force pushed it that substep, split as MuJoCo computes it: the motor (``qfrc_actuator``),
  damping (``qfrc_passive``), the hand's contacts (``J_p^T f`` of each contact, from ``mj_contactForce`` and
  ``mj_jac``) and the other constraints (the coupled-joint equality, joint limits: ``qfrc_constraint``
  minus the contacts'); and whether the finger's link was touching the bottle;
* **hard contacts** (a single hand-bottle contact past ``FORCE_EVENT`` = gate v2's 46 N): the link and part,
  the contact's effective mass along its normal (``1 / efc_diagA`` of its normal row: the mass the
  solver sees; a link on a chain whose root is welded to the world, like the right hand's, can be
  immovable), the normal approach speed before the substep (``efc_vel``) and the depth;
* **coasting**: rotation the gate does not explain, and how much of it came within ``COAST_WINDOW`` s of
  the last explained substep (the cap running on after a finger lost it), with the cap's friction
  deceleration (``frictionloss / I``) beside it.

    python benchmarks/stroke_mechanisms.py --episodes 4 --out results/benchmarks/stroke_mechanisms.json
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from bench_common import emit_json, stdout_for_json_only, verdict  # noqa: E402
from judge_gate import POLICIES, ROOT  # noqa: E402

from vtao_lib.config import load_config  # noqa: E402
from vtao_lib.sim.env import BimanualBottleCapEnv  # noqa: E402
from vtao_lib.sim.pinch_gait import scripted_actions  # noqa: E402
from vtao_lib.study.committed import load_study_policy  # noqa: E402
from vtao_lib.study.learners import EVAL_SEED, learner_env, policy_action  # noqa: E402

JOINT_EVENT = 8.0  # rad/s: twice the motors' 4 rad/s
FORCE_EVENT = 46.0  # N: gate v2's single-contact limit
COAST_WINDOW = 0.005  # s after the last explained substep
PINCH_PROFILE = "config/study/pinch_wrap_mujoco.yaml"
LIMIT_BAND = 0.01  # rad: a joint this close to an end of its range is at its limit
PERCENTILES = (("p10", 10), ("median", 50), ("max", 100))


class Forensics:
    """Wraps a MuJoCo scene's substep meter: after each substep it records the events above."""

    def __init__(self, env: BimanualBottleCapEnv):
        self.env, self.scene = env, env.scene
        self.fast: list[dict] = []
        self.hard: list[dict] = []
        self.rotation = {"explained": 0.0, "unexplained": 0.0, "unexplained_coasting": 0.0}
        self.since_explained = np.inf
        self.dt = self.scene.m.opt.timestep
        self._lean = None

    def attach(self) -> None:
        meter = self.scene.meter
        self._lean = meter.measure

        def measure(d_theta, tracker, link_forces):
            before = tracker.explained
            flag = self._lean(d_theta, tracker, link_forces)
            self._record(d_theta, tracker.explained != before or abs(d_theta) <= 1e-9)
            return flag

        meter.measure = measure

    def detach(self) -> None:
        self.scene.meter.measure = self._lean

    def _record(self, d_theta: float, explained: bool) -> None:
        scene, d = self.scene, self.scene.d
        key = "explained" if explained else "unexplained"
        self.rotation[key] += abs(d_theta)
        if explained and abs(d_theta) > 1e-9:
            self.since_explained = 0.0
        else:
            self.since_explained += self.dt
            if not explained and self.since_explained <= COAST_WINDOW:
                self.rotation["unexplained_coasting"] += abs(d_theta)
        contacts = self._hand_contacts()
        for hand in (scene.right, scene.left):
            for k, dof in enumerate(hand.dadr.tolist()):
                if abs(d.qvel[dof]) > JOINT_EVENT:
                    self.fast.append(self._fast_joint(hand.side, k, dof, contacts))
        for c in contacts:
            if c["force"] > FORCE_EVENT:
                self.hard.append({k: v for k, v in c.items() if k not in ("id", "body")})

    def _hand_contacts(self) -> list[dict]:
        """Hand-bottle contacts of the substep: id, side, link, part, hand body, normal force, the world
        force on the hand [3], effective mass, normal approach speed, depth."""
        scene, m, d = self.scene, self.scene.m, self.scene.d
        out, wrench = [], np.zeros(6)
        pairs, dist = scene._hand_bottle_pairs()
        for (k, hand_geom, part_geom), depth in zip(pairs.tolist(), dist.tolist(), strict=True):
            mujoco.mj_contactForce(m, d, k, wrench)
            frame = d.contact.frame[k].reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
            on_hand = frame.T @ wrench[:3]  # the force geom1 exerts on geom2, world
            if d.contact.geom[k][0] == hand_geom:
                on_hand = -on_hand
            row = d.contact.efc_address[k]
            body = int(m.geom_bodyid[hand_geom])
            out.append({
                "id": k, "body": body, "side": "right" if scene.geom_side[hand_geom] == 1 else "left",
                "link": m.body(body).name, "part": "cap" if scene.geom_on_cap[part_geom] else "body",
                "force": float(wrench[0]), "world_force": on_hand,
                "effective_mass": float(1.0 / d.efc_diagA[row]),
                "approach_speed": float(-d.efc_vel[row]), "depth": float(max(-depth, 0.0)),
            })  # fmt: skip
        return out

    def _fast_joint(self, side: str, k: int, dof: int, contacts: list[dict]) -> dict:
        m, d = self.scene.m, self.scene.d
        jacp = np.zeros((3, m.nv))
        by_contacts = 0.0
        for c in contacts:
            mujoco.mj_jac(m, d, jacp, None, d.contact.pos[c["id"]], c["body"])
            by_contacts += float(jacp[:, dof] @ c["world_force"])
        velocity = float(d.qvel[dof])
        sign = np.sign(velocity)
        forces = {
            "motor": float(d.qfrc_actuator[dof]),
            "damping": float(d.qfrc_passive[dof]),
            "contacts": by_contacts,
            "other_constraints": float(d.qfrc_constraint[dof]) - by_contacts,
        }
        pushing = max(forces, key=lambda name: sign * forces[name])  # the term most along the motion
        jnt = m.dof_jntid[dof]
        lo, hi = m.jnt_range[jnt]
        q = d.qpos[m.jnt_qposadr[jnt]]
        at_limit = bool(m.jnt_limited[jnt]) and bool(min(q - lo, hi - q) < LIMIT_BAND)
        touching = any(c["side"] == side for c in contacts)
        return {
            "joint": m.joint(jnt).name, "speed": velocity, "forces": forces, "pushing": pushing,
            "hand_touching": touching, "at_limit": at_limit,
        }  # fmt: skip


def policy_episodes(episodes: int) -> list[Forensics]:
    model, norm, cfg, inputs = load_study_policy(POLICIES["pinch_stage1"], None)
    env = learner_env(cfg, 1, list(cfg.bottles.seen), inputs=inputs)
    out = []
    try:
        for e in range(episodes):
            bottle = cfg.bottles.seen[e % len(cfg.bottles.seen)]
            obs, _ = env.reset(seed=EVAL_SEED + 100 * bottle, options={"bottle": bottle})
            found = Forensics(env.unwrapped if hasattr(env, "unwrapped") else env)
            found.attach()
            done = False
            while not done:
                obs, _, terminated, truncated, _ = env.step(policy_action(model, norm, obs, inputs))
                done = terminated or truncated
            found.detach()
            out.append(found)
    finally:
        env.close()
    return out


def scripted_episodes(episodes: int) -> list[Forensics]:
    cfg = load_config(str(ROOT / PINCH_PROFILE))
    env = BimanualBottleCapEnv(stage=1, bottles=list(cfg.bottles.seen), obs_keys=("joint_pos",), config=cfg)
    out = []
    try:
        for e in range(episodes):
            bottle = cfg.bottles.seen[e % len(cfg.bottles.seen)]
            env.reset(seed=EVAL_SEED + 100 * bottle, options={"bottle": bottle})
            found = Forensics(env)
            found.attach()
            for action in scripted_actions(env):
                *_, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
            found.detach()
            out.append(found)
    finally:
        env.close()
    return out


def summary(runs: list[Forensics]) -> dict:
    fast = [event for run in runs for event in run.fast]
    hard = [event for run in runs for event in run.hard]
    rotation = {k: sum(run.rotation[k] for run in runs) for k in runs[0].rotation}
    scene = runs[0].scene
    cap_inertia = float(scene.m.dof_M0[scene.cap_dadr]) if hasattr(scene.m, "dof_M0") else None
    out = {
        "episodes": len(runs),
        "fast_joint_substeps": len(fast),
        "fast_joints": dict(Counter(e["joint"] for e in fast).most_common(8)),
        "fast_pushed_by": dict(Counter(e["pushing"] for e in fast).most_common()),
        "fast_with_hand_touching": sum(e["hand_touching"] for e in fast),
        "fast_at_joint_limit": sum(e["at_limit"] for e in fast),
        "fast_pushed_by_when_not_at_limit": dict(
            Counter(e["pushing"] for e in fast if not e["at_limit"]).most_common()
        ),
        "fast_speed_max": max((abs(e["speed"]) for e in fast), default=0.0),
        "hard_contact_substeps": len(hard),
        "hard_links": dict(
            Counter(f"{e['side']} {e['link']} on the {e['part']}" for e in hard).most_common(8)
        ),
        "rotation_rad": rotation,
        "cap_friction_deceleration": (
            float(scene.m.dof_frictionloss[scene.cap_dadr]) / cap_inertia if cap_inertia else None
        ),
    }
    if hard:
        for key in ("force", "effective_mass", "approach_speed", "depth"):
            values = np.array([e[key] for e in hard])
            out[f"hard_{key}"] = {q: float(np.percentile(values, p)) for q, p in PERCENTILES}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    started = time.perf_counter()
    with stdout_for_json_only():
        result = {
            "benchmark": "stroke_mechanisms",
            "config": [str(ROOT / PINCH_PROFILE)],  # the policy: its state.json's
            "learned_pinch_stage1": summary(policy_episodes(args.episodes)),
            "scripted_pinch_stage1": summary(scripted_episodes(args.episodes)),
        }
    emit_json({**result, **verdict({}, started)}, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
