"""The left wrap pre-grasp and its hold: geometry against the bottle's own dimensions, and a free bottle
held upright while the right pinch twists its cap."""

from __future__ import annotations

import numpy as np
import pytest

from vtao_lib.assets.bottles import make_bottle_set
from vtao_lib.assets.hand_model import KEYPOINT_NAMES, keypoints
from vtao_lib.config import load_config
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.left_wrap import solve_left_wrap, wrap_squeeze_pose
from vtao_lib.sim.pinch_gait import scripted_actions
from vtao_lib.sim.pregrasp import LEFT_HAND_ROTATION, left_pregrasp

PAD = 0.007  # m, fingertip capsule radius (hand_model's distal capsule)
GAP = 0.004  # m, the pre-grasp's clearance off the body
TIPS = [KEYPOINT_NAMES.index(f"{d}_tip") for d in ("th", "ff", "mf", "rf", "lf")]


@pytest.fixture(scope="module")
def bottles():
    cfg = load_config()
    return make_bottle_set(cfg.bottles.seed, cfg.bottles.count)


def _radius_at(bottle, z):
    """The body's radius at height z, read from its collision cylinders."""
    return next(c.radius for c in bottle.body_collision if c.z_min <= z <= c.z_max)


def _tips(q, root):
    return root + keypoints(q, "left")[TIPS] @ LEFT_HAND_ROTATION.T  # [5, 3] world (bottle at the origin)


@pytest.mark.parametrize("index", [1, 7])  # a short, wide bottle and a tall, slim one
def test_wrap_puts_the_thumb_opposite_the_four_fingers_round_the_body(bottles, index):
    """Each pad 4 mm (within 1.5 mm) off the body at its height; the four fingertips round the far side
    (-60 to -15 degrees from +x), the thumb round the near side (its range 165 to 215, which it misses by
    up to 5 degrees on the short wide bottles: not on the fingers' side, as fits from random guesses ended
    on 2 of 15 bottles); every point of the hand below
    the body's top and above the table, and no keypoint inside the body."""
    bottle = bottles[index]
    q, root = solve_left_wrap(bottle)
    tips = _tips(q, root)
    gaps = [np.hypot(x, y) - _radius_at(bottle, z) - PAD for x, y, z in tips]
    np.testing.assert_allclose(gaps, GAP, atol=1.5e-3)
    angles = np.degrees(np.arctan2(tips[:, 1], tips[:, 0]))
    assert 165 - 1 <= angles[0] % 360 <= 215 + 6
    assert np.all((angles[1:] >= -61) & (angles[1:] <= -14))
    points = root + keypoints(q, "left") @ LEFT_HAND_ROTATION.T  # [21, 3]
    assert points[:, 2].max() < bottle.body_height and points[:, 2].min() > 0.005
    inside = [np.hypot(x, y) < _radius_at(bottle, z) for x, y, z in points if z < bottle.body_height]
    assert not any(inside)
    assert left_pregrasp(bottle, "wrap")[0] == pytest.approx(q)  # seeded: the same pose every time
    with pytest.raises(ValueError, match="env.left_pregrasp"):
        left_pregrasp(bottle, "claw")


def test_squeeze_presses_each_pad_into_the_body(bottles):
    """The hold's pose keeps the wrist and aims the four fingertips 6 mm inside the surface (10 mm deeper
    than the pre-grasp), within 1 mm, and the thumb, nearer its joint limits, at least 4 mm inside."""
    bottle = bottles[7]
    home, root = solve_left_wrap(bottle)
    q = wrap_squeeze_pose(home, root, bottle, press=0.006)
    assert q[:2] == pytest.approx(home[:2])  # WRJ1, WRJ0
    gaps = [np.hypot(x, y) - _radius_at(bottle, z) - PAD for x, y, z in _tips(q, root)]
    np.testing.assert_allclose(gaps[1:], -0.006, atol=1e-3)
    assert -0.0075 < gaps[0] < -0.004


# How far the held body may turn about its own axis (rad). PyBullet's hold lets it turn further, and where
# it ends differs between processors: this episode 0.14 rad on one machine, -0.29 on another; its protocol's
# episodes of bottle 7 0.14 and 0.34 (gait_protocol_pinch_wrap_pybullet_stage2.json).
BODY_TURN = {"pinch_wrap_mujoco": 0.2, "pinch_wrap": 0.35}


@pytest.mark.parametrize("profile", ["pinch_wrap_mujoco", "pinch_wrap"], ids=["mujoco", "pybullet"])
def test_the_wrap_holds_a_free_bottle_while_the_pinch_twists_its_cap(profile):
    """Stage 2 (bottle free), bottle 7: the scripted hold and pinch twist turn the cap past 4 rad, honestly,
    with the bottle upright (tilt under 0.2 rad) and turned little about its axis (``BODY_TURN``); the
    hands start clear of the bottle and of each other."""
    cfg = load_config(f"config/study/{profile}.yaml")
    env = BimanualBottleCapEnv(stage=2, obs_keys=("joint_pos",), config=cfg)
    try:
        env.reset(seed=50_700, options={"bottle": 7})
        assert env.scene.left_links_on_body() == 0
        for action in scripted_actions(env):
            *_, terminated, truncated, info = env.step(action)
            assert not terminated
        summary = info["episode_summary"]
        assert summary["honest_success"] and summary["cap_angle"] > 4.0
        assert summary["left_links_on_body"] >= 2 and summary["max_hand_contact_force"] == 0.0
        pos, rot = env.scene.bottle_frame()
        assert np.arccos(rot[2, 2]) < 0.2 and abs(np.arctan2(rot[1, 0], rot[0, 0])) < BODY_TURN[profile]
    finally:
        env.close()


def test_left_hold_scripts_the_left_hand_in_stage_2_and_adds_the_scaled_residual():
    """``learnability.left_hold``: in stage 2 the right hand's 20 components are the policy's, the left's 26
    the hold whatever the policy's left part (residual 0), which keeps a free bottle upright with at least
    two left links on it; with ``left_hold_residual`` 0.1 the left part is that hold + 0.1 x the policy's,
    clipped to [-1, 1]. Stage 1 takes the policy's action as it is, unless ``left_hold_stage1``."""
    from vtao_lib.study.learners import learner_env

    def applied_actions(cfg, stage, actions):
        env = learner_env(cfg, stage, bottles=[7], episode_length=len(actions) + 1)
        try:
            env.reset(seed=0)
            applied, inner = [], env.env.step
            env.env.step = lambda a: (applied.append(np.array(a)), inner(a))[1]
            for action in actions:
                env.step(action)
            return np.array(applied), env.unwrapped
        finally:
            env.close()

    cfg = load_config("config/study/pinch_wrap_hold_guard_asym_explained_ppo_mujoco.yaml")
    rng = np.random.default_rng(0)
    actions = np.zeros((30, 46))
    actions[:, 20:] = rng.uniform(-1, 1, (30, 26))  # the policy's left part: ignored at residual 0
    applied, env = applied_actions(cfg, 2, actions)
    hold = applied[0, 20:]
    np.testing.assert_array_equal(applied[:, :20], 0.0)
    np.testing.assert_array_equal(applied[:, 20:], np.tile(hold, (30, 1)))
    assert np.abs(hold[:20]).max() > 0.05 and np.all(hold[20:] == 0.0)  # fingers close, the base stays
    pos, rot = env.scene.bottle_frame()
    assert np.arccos(rot[2, 2]) < 0.1 and env.scene.left_links_on_body() >= 2

    stage1 = learner_env(cfg, 1, bottles=[7], episode_length=2)
    assert isinstance(stage1, BimanualBottleCapEnv)  # nothing between the policy and the env
    stage1.close()
    both = load_config("config/study/pinch_wrap_holdboth_guard_asym_explained_ppo_mujoco.yaml")
    applied, _ = applied_actions(both, 1, actions[:2])  # left_hold_stage1: the hold in stage 1 too
    np.testing.assert_array_equal(applied[:, 20:], np.tile(hold, (2, 1)))

    residual = load_config("config/study/pinch_wrap_holdres_guard_asym_explained_ppo_mujoco.yaml")
    ramp = np.tile(np.linspace(-1, 1, 46), (2, 1))
    applied, _ = applied_actions(residual, 2, ramp)
    np.testing.assert_allclose(applied[:, :20], ramp[:, :20])
    np.testing.assert_allclose(applied[:, 20:], np.clip(hold + 0.1 * ramp[:, 20:], -1, 1), atol=1e-12)
