"""Nothing silent in the physics: a contact that is not a hand's, or a body, past a bound is a physics error
that names its bodies, on both backends; the breaches themselves against values worked out by hand."""

import dataclasses

import mujoco
import numpy as np
import pybullet as p
import pytest

from vtao_lib.config import load_config
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.physics_bounds import (
    Breach,
    cap_breaches,
    contact_breaches,
    describe,
    speed_breaches,
)
from vtao_lib.study import BASE_PROFILE

BOUNDS = load_config().env.physics_bounds  # 500 N, 150 rad/s, 5 m/s, 100 rad/s


def _env(backend: str, stage: int = 2) -> BimanualBottleCapEnv:
    cfg = load_config(BASE_PROFILE)  # the fingertip and palm pre-grasps: solved in a moment
    return BimanualBottleCapEnv(
        stage=stage,
        obs_keys=("joint_pos",),
        config=dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, backend=backend)),
    )


@pytest.fixture(scope="module")
def mj_env():
    env = _env("mujoco")
    yield env
    env.close()


def _hands_away(scene) -> None:
    """Lift both hands' roots a metre (MuJoCo; the next reset puts them back)."""
    for hand in (scene.right, scene.left):
        pos, rot = hand.root_frame()
        hand.set_root_pose(pos + np.array([0.0, 0.0, 1.0]), rot)
    mujoco.mj_forward(scene.m, scene.d)


def _assert_physics_error(env, info, terminated, reward, bodies, cause):
    assert terminated and info["physics_error"] and reward == 0.0
    assert info["physics_error_bodies"] == bodies and cause in info["physics_error_cause"]
    assert not info["success"] and not info["honest_success"]
    summary = info["episode_summary"]
    assert summary["physics_error"] and summary["physics_error_bodies"] == bodies
    assert not summary["success"] and not summary["honest_success"]


# ----- the breaches ---------------------------------------------------------------------------------------
def test_a_contact_breach_is_one_per_pair_at_its_largest_force():
    contacts = [("table", "bottle", 40.0), ("bottle", "table", 900.0), ("table", "left palm", 600.0)]
    assert contact_breaches(contacts, 500.0) == [
        Breach(("bottle", "table"), "bottle-table contact 900 N > 500 N"),
        Breach(("left palm", "table"), "left palm-table contact 600 N > 500 N"),
    ]
    assert contact_breaches(contacts[:1], 500.0) == []


def test_speed_breaches_spare_the_caps_spin_and_judge_it_by_its_own_bound():
    names = ["bottle", "cap", "right ffdistal"]
    breaches = speed_breaches(names, np.array([6.0, 0.1, 1.0]), np.array([1.0, 400.0, 120.0]), BOUNDS)
    assert breaches == [
        Breach(("bottle",), "bottle at 6 m/s > 5 m/s"),
        Breach(("right ffdistal",), "right ffdistal at 120 rad/s > 100 rad/s"),
    ]
    assert cap_breaches(-400.0, 150.0) == [Breach(("cap",), "cap turning at 400 rad/s > 150 rad/s")]
    assert cap_breaches(149.0, 150.0) == []
    assert describe(breaches) == (
        "bottle at 6 m/s > 5 m/s; right ffdistal at 120 rad/s > 100 rad/s",
        ["bottle", "right ffdistal"],
    )


def test_mujoco_body_speeds_are_those_of_the_centres_of_mass(mj_env):
    """The free bottle given v = (3, 4, 0) m/s at its origin and w = (2, 0, 0) rad/s: its centre of mass, c
    above the origin, moves v + w x (0, 0, c) = (3, 4 - 2c, 0)."""
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    scene.d.qvel[scene.free_dadr : scene.free_dadr + 6] = [3.0, 4.0, 0.0, 2.0, 0.0, 0.0]
    mujoco.mj_forward(scene.m, scene.d)
    names, linear, angular = scene.body_speeds()
    c = scene.bottle.body.center_mass[2]
    bottle = names.index("bottle")
    assert linear[bottle] == pytest.approx(np.hypot(3.0, 4.0 - 2.0 * c), rel=1e-9)
    assert angular[bottle] == pytest.approx(2.0, rel=1e-9)
    assert {"table", "world"}.isdisjoint(names) and {"cap", "right ffdistal", "left palm"} <= set(names)


# ----- in the running sim -----------------------------------------------------------------------------------
def test_a_sound_step_is_no_physics_error(mj_env):
    mj_env.reset(seed=0, options={"bottle": 0})
    _, _, _, _, info = mj_env.step(np.zeros(46))
    assert not info["physics_error"]
    assert (info["physics_error_cause"], info["physics_error_bodies"]) == ("", [])


def test_a_flung_bottle_is_a_physics_error_naming_it(mj_env):
    """Launched up at 10 m/s under the lifted hands (0.65 m up, short of them): after the step's 1/15 s of
    gravity, 9.35 m/s, cap and all."""
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    _hands_away(scene)
    scene.d.qvel[scene.free_dadr + 2] = 10.0
    _, reward, terminated, _, info = mj_env.step(np.zeros(46))
    _assert_physics_error(mj_env, info, terminated, reward, ["bottle", "cap"], "bottle at 9.3")


def test_a_cap_spun_past_its_bound_is_a_physics_error(mj_env):
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    _hands_away(scene)
    scene.d.qvel[scene.cap_dadr] = 400.0
    _, reward, terminated, _, info = mj_env.step(np.zeros(46))
    peak = info["episode_peak_cap_speed"]  # after the first substep: the hinge's friction slows it
    assert 150.0 < peak <= 400.0
    _assert_physics_error(mj_env, info, terminated, reward, ["cap"], f"cap turning at {peak:.3g} rad/s")


def test_a_model_edited_to_overlap_is_a_physics_error_naming_cap_and_body(mj_env):
    """The cap's hinge 1 mm down into the body, and MuJoCo's parent-child filter off (as PyBullet's
    self-collision would collide them): the two press each other past 500 N every substep."""
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    m, cap = scene.m, scene.m.body("cap").id
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    m.body_pos[cap, 2] -= 0.001
    try:
        mujoco.mj_forward(m, scene.d)
        _, reward, terminated, _, info = mj_env.step(np.zeros(46))
    finally:
        m.body_pos[cap, 2] += 0.001
        m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
    _assert_physics_error(mj_env, info, terminated, reward, ["bottle", "cap"], "bottle-cap contact")


def test_pybullet_names_a_flung_bottle_too():
    env = _env("pybullet")
    try:
        env.reset(seed=0, options={"bottle": 0})
        scene = env.scene
        for body, y in ((scene.right.body, -0.8), (scene.left.body, 0.8)):
            p.resetBasePositionAndOrientation(body, [0.0, y, 0.5], [0, 0, 0, 1], physicsClientId=scene.client)
        p.resetBaseVelocity(scene.bottle_id, [0.0, 0.0, 10.0], [0.0, 0.0, 0.0], physicsClientId=scene.client)
        _, reward, terminated, _, info = env.step(np.zeros(46))
        _assert_physics_error(env, info, terminated, reward, ["bottle", "cap"], "bottle at 9.3")
    finally:
        env.close()
