"""The right pinch pre-grasp and its twist: geometry against the bottle's own dimensions, the cycle by hand,
and the twist turning a cap the fingertip gait never turns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtao_lib.assets.bottles import make_bottle_set
from vtao_lib.assets.hand_model import KEYPOINT_NAMES, keypoints
from vtao_lib.config import load_config
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.pinch_gait import pinch_waypoints, scripted_actions
from vtao_lib.sim.pregrasp import RIGHT_HAND_ROTATION, right_pinch_targets, right_pregrasp, solve_right_pinch

PAD = 0.007  # m, fingertip capsule radius (hand_model's distal capsule)
GAP = 0.004  # m, the pre-grasp's clearance off the cap


@pytest.fixture(scope="module")
def bottles():
    cfg = load_config()
    return make_bottle_set(cfg.bottles.seed, cfg.bottles.count)


def test_pinch_targets_oppose_the_thumb_to_the_two_fingers(bottles):
    bottle = bottles[0]
    rho = bottle.cap_radius + PAD + GAP
    z = bottle.cap_joint_xyz[2] + bottle.cap_height / 2
    thumb, ff, mf = right_pinch_targets(bottle)
    np.testing.assert_allclose(thumb, [-rho, 0.0, z], atol=1e-12)  # the near side (-x)
    assert ff[0] > 0 and mf[0] > 0 and ff[1] == pytest.approx(0.011) and mf[1] == pytest.approx(-0.011)
    np.testing.assert_allclose([np.hypot(*ff[:2]), np.hypot(*mf[:2])], [rho, rho])
    # A quarter turn counter-clockwise carries the thumb from -x to -y; pressed 5 mm in, it is 5 mm closer.
    turned = right_pinch_targets(bottle, turn=math.pi / 2, gap=-0.005)
    np.testing.assert_allclose(turned[0], [0.0, -(bottle.cap_radius + PAD - 0.005), z], atol=1e-12)


@pytest.mark.parametrize("index", [0, 5])
def test_pinch_puts_thumb_and_fingertips_around_the_cap(bottles, index):
    """The solved pose's forward kinematics: thumb tip on the cap's near side, first and middle fingertips
    on its far side, each within 1 mm of its place at the cap's mid-height and 4 mm off its surface."""
    bottle = bottles[index]
    q, base = solve_right_pinch(bottle)
    names = ("th_tip", "ff_tip", "mf_tip")
    tips = base + keypoints(q, "right")[[KEYPOINT_NAMES.index(n) for n in names]] @ RIGHT_HAND_ROTATION.T
    z = bottle.cap_joint_xyz[2] + bottle.cap_height / 2
    np.testing.assert_allclose(tips[:, 2], z, atol=1e-3)
    np.testing.assert_allclose(np.hypot(tips[:, 0], tips[:, 1]), bottle.cap_radius + PAD + GAP, atol=1e-3)
    assert tips[0, 0] < -0.01 and tips[1, 0] > 0.01 and tips[2, 0] > 0.01
    assert right_pregrasp(bottle, "pinch")[0] == pytest.approx(q)  # seeded: the same pose every time
    with pytest.raises(ValueError, match="env.right_pregrasp"):
        right_pregrasp(bottle, "claw")


def test_pinch_cycle_by_hand():
    s, p, c = 0.5, 0.005, 0.004
    expected = [(-s, -p), (-s, -p), (0.0, -p), (s, -p), (s, c), (s, c), (0.0, c), (-s, c)]
    got = pinch_waypoints(8, s, p)
    assert len(got) == 8
    for (turn, gap), (want_turn, want_gap) in zip(got, expected, strict=True):
        assert turn == pytest.approx(want_turn) and gap == pytest.approx(want_gap)


@pytest.mark.parametrize("profile", ["pinch_mujoco", "pinch"], ids=["mujoco", "pybullet"])
def test_pinch_twist_turns_a_cap_the_fingertip_gait_never_turns(profile):
    """Bottle 5 (12.1 mm cap): no fingertip gait setting turns it on MuJoCo (README); the pinch twist does,
    honestly, on both backends."""
    cfg = load_config(f"config/study/{profile}.yaml")
    env = BimanualBottleCapEnv(stage=1, obs_keys=("joint_pos",), config=cfg)
    try:
        env.reset(seed=50_500, options={"bottle": 5})
        actions = scripted_actions(env)
        assert actions.shape == (100, 46) and np.all(np.abs(actions) <= 1.0)
        for action in actions:
            *_, terminated, truncated, info = env.step(action)
        summary = info["episode_summary"]
        assert summary["honest_success"] and summary["cap_angle"] > 4.0
        assert summary["explained_fraction"] > 0.9 and summary["max_contact_force"] < 20.0
        assert summary["max_penetration"] < 0.005 and summary["max_hand_contact_force"] == 0.0
    finally:
        env.close()


def test_left_hand_policy_plays_the_twist_on_the_right_and_the_policy_on_the_left():
    """``learnability.left_only``: the policy's [26] action is the left hand's (20 joints, 6 base), the
    right hand's 20 components are the pinch twist's row of the step."""
    from vtao_lib.study.learners import learner_env

    cfg = load_config("config/study/pinch_left_guard_asym_ppo_mujoco.yaml")
    env = learner_env(cfg, 1, bottles=[0], episode_length=6)
    try:
        assert env.action_space.shape == (26,)
        obs, _ = env.reset(seed=0)
        assert obs["gait_phase"].shape == (3,)
        script = scripted_actions(env.unwrapped)  # [6, 46], the episode's bottle
        applied = []
        inner = env.env.step
        env.env.step = lambda a: (applied.append(np.array(a)), inner(a))[1]
        left = np.linspace(-0.9, 0.9, 26)
        for _ in range(3):
            env.step(left)
        for t, action in enumerate(applied):
            np.testing.assert_array_equal(action[:20], script[t, :20])
            np.testing.assert_allclose(action[20:], left)
        assert np.abs(script[:3, :20]).max() > 0.1  # the pinch moves the right hand
    finally:
        env.close()
