"""The scripted twist gait: its actions, and that the env counts a friction-driven twist as explained."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vtao_lib.assets.hand_model import ACTUATED_JOINT_NAMES
from vtao_lib.config import load_config
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.scripted import backend_gait, gait_period, twist_gait
from vtao_lib.study import BASE_PROFILE

GAIT_BOTTLE = 3  # a seen bottle on which the open-loop gait unscrews the cap

# The fingertip and palm pre-grasps these tests were written for (the default profile's are the pinch and
# the wrap): the study's base profile's task.
FINGERTIP_TASK = BASE_PROFILE


def test_gait_actions_move_only_the_twisting_and_grasping_joints():
    actions = twist_gait(24, period=12)
    assert actions.shape == (24, 46)
    assert np.all(np.abs(actions) <= 1.0)
    ff2, ff3 = ACTUATED_JOINT_NAMES.index("FFJ2"), ACTUATED_JOINT_NAMES.index("FFJ3")
    # First step of a period: press (1.0) with the abduction at +amplitude; half a period later: lift, -1.
    assert actions[0, ff2] == 1.0 and actions[0, ff3] == 1.0
    assert actions[6, ff2] == -0.6 and actions[6, ff3] == pytest.approx(-1.0)
    assert actions[12, ff3] == 1.0  # the next period starts again
    right_moving = set(np.flatnonzero(np.abs(actions[:, :20]).sum(axis=0)))
    names = {"FFJ2", "MFJ2", "FFJ3", "MFJ3"}
    assert right_moving == {ACTUATED_JOINT_NAMES.index(n) for n in names}
    assert actions[-1, 41] == pytest.approx(-0.8)  # left base y, toward the bottle
    with pytest.raises(ValueError, match="period"):
        twist_gait(10, period=1)


def test_gait_period_is_0_4_s():
    assert gait_period(15) == 6 and gait_period(30) == 12 and gait_period(1) == 2


def _run_gait(physics_hz: int | None = None, amplitude: float = 1.0, steps: int = 100) -> dict:
    cfg = load_config(FINGERTIP_TASK)
    if physics_hz is not None:
        physics = dataclasses.replace(cfg.env.physics, physics_hz=physics_hz)
        cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, physics=physics))
    env = BimanualBottleCapEnv(stage=1, obs_keys=("tactile",), episode_length=steps, config=cfg)
    try:
        env.reset(seed=0, options={"bottle": GAIT_BOTTLE})
        for action in twist_gait(steps, gait_period(cfg.env.physics.control_hz), amplitude=amplitude):
            _, _, terminated, truncated, info = env.step(action)
        assert terminated or truncated
        return info["episode_summary"]
    finally:
        env.close()


def test_friction_twist_is_an_honest_success():
    summary = _run_gait()
    assert summary["cap_angle"] > 4.0
    assert summary["explained_fraction"] > 0.9
    assert summary["max_penetration"] < 0.005
    assert summary["max_contact_force"] < 20.0
    assert summary["honest_success"]


def test_twist_survives_doubled_substeps():
    base, doubled = _run_gait(), _run_gait(physics_hz=960)
    assert doubled["cap_angle"] > 4.0
    assert doubled["cap_angle"] == pytest.approx(base["cap_angle"], rel=0.3)


def test_reversed_gait_screws_the_cap_on_and_is_explained_too():
    summary = _run_gait(amplitude=-1.0, steps=40)
    assert summary["cap_angle"] < -0.1
    assert summary["explained_fraction"] > 0.9
    assert not summary["success"]


SHORTEST_SEEN_BOTTLE = 2  # 0.110 m body: where a raised left thumb reached the right fingers


def _env(backend: str, steps: int) -> BimanualBottleCapEnv:
    cfg = load_config(FINGERTIP_TASK)
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, backend=backend))
    return BimanualBottleCapEnv(stage=1, obs_keys=("joint_pos",), episode_length=steps, config=cfg)


@pytest.mark.parametrize("backend", ["pybullet", "mujoco"])
def test_gait_keeps_the_hands_apart_on_the_shortest_bottle(backend):
    """The left pre-grasp's thumb stays below the body's top: the hands never touch through the gait
    (with the thumb half-raised, THJ4 = THJ3 = 0.6, it pressed the right fingers with 5-17 N here)."""
    env = _env(backend, 40)
    try:
        env.reset(seed=0, options={"bottle": SHORTEST_SEEN_BOTTLE})
        for action in backend_gait(env.cfg, 40):
            *_, info = env.step(action)
        assert info["episode_summary"]["max_hand_contact_force"] == 0.0
    finally:
        env.close()


@pytest.mark.parametrize("backend", ["pybullet", "mujoco"])
def test_left_hand_raised_into_the_right_one_is_reported(backend):
    """The left base 8 cm up and toward the bottle with its thumb raised meets the right fingers: the
    episode reports the force between the hands (a few N), which a twist never needs."""
    env = _env(backend, 20)
    action = np.zeros(46)
    action[[40, 41]] = -1.0  # base: up (its x axis is world -z) and toward the bottle
    action[[20 + ACTUATED_JOINT_NAMES.index(j) for j in ("THJ4", "THJ3")]] = -1.0  # thumb raised
    try:
        env.reset(seed=0, options={"bottle": SHORTEST_SEEN_BOTTLE})
        for _ in range(20):
            *_, info = env.step(action)
        assert 1.0 < info["episode_summary"]["max_hand_contact_force"] < 50.0
    finally:
        env.close()
