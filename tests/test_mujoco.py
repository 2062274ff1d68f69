"""The MuJoCo backend: the same task as PyBullet's, its physics checked against values worked out by hand.

Small budgets for a 2-core machine: state observations, one model per test module where the physics is
left as found, and short episodes.
"""

import dataclasses

import mujoco
import numpy as np
import pybullet as p
import pytest
import reference_bookkeeping as reference

from vtao_lib.assets.bottles import load_bottle_from_files, make_bottle_set
from vtao_lib.assets.hand_model import COUPLED_JOINTS, JOINT_NAMES
from vtao_lib.config import ConfigError, config_from_dict, load_config, to_dict
from vtao_lib.sim.camera import FAR, NEAR
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.sim.mujoco.scene import MujocoScene
from vtao_lib.sim.pinch_gait import scripted_actions
from vtao_lib.sim.scripted import backend_gait
from vtao_lib.study import BASE_PROFILE

STATE_KEYS = ("tactile", "joint_pos", "joint_vel", "object_state")
CAP_FRICTION = 0.05  # N·m, default.yaml env.physics.cap_joint_friction

# The fingertip and palm pre-grasps these tests were written for (the default profile's are the pinch and
# the wrap): the study's base profile's task.
FINGERTIP_TASK = BASE_PROFILE


def _config(backend: str = "mujoco", **env):
    cfg = load_config(FINGERTIP_TASK)
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, backend=backend, **env))


def _make(backend: str = "mujoco", stage: int = 1, obs_keys=STATE_KEYS, **kw) -> BimanualBottleCapEnv:
    env_kw = {k: kw.pop(k) for k in ("init_joint_noise", "init_base_noise") if k in kw}
    return BimanualBottleCapEnv(stage=stage, obs_keys=obs_keys, config=_config(backend, **env_kw), **kw)


@pytest.fixture(scope="module")
def mj_env():
    env = _make(bottles="all")
    yield env
    env.close()


def _hands_away(scene: MujocoScene) -> None:
    """Lift both hands' roots a metre above their poses: nothing touches the bottle."""
    for hand in (scene.right, scene.left):
        pos, rot = hand.root_frame()
        hand.set_root_pose(pos + np.array([0.0, 0.0, 1.0]), rot)
    mujoco.mj_forward(scene.m, scene.d)


def test_same_spaces_as_pybullet():
    keys = ("rgb", *STATE_KEYS)
    envs = [_make(backend, obs_keys=keys, image_size=32) for backend in ("pybullet", "mujoco")]
    try:
        assert envs[0].action_space == envs[1].action_space
        assert envs[0].observation_space == envs[1].observation_space
        obs, _ = envs[1].reset(seed=0)
        assert envs[1].observation_space.contains(obs)
        obs, *_ = envs[1].step(np.random.default_rng(0).uniform(-1, 1, 46).astype(np.float32))
        assert envs[1].observation_space.contains(obs)
        assert obs["rgb"].std() > 5.0  # a scene, not a blank frame
    finally:
        for env in envs:
            env.close()


def test_same_seed_same_actions_same_episode():
    actions = np.random.default_rng(7).uniform(-1, 1, (8, 46))
    runs = []
    for _ in range(2):
        env = _make()
        try:
            obs, _ = env.reset(seed=11)
            rows = [obs["joint_pos"]]
            for a in actions:
                obs, reward, *_ = env.step(a)
                rows.append(np.append(obs["joint_pos"], reward))
            runs.append(rows)
        finally:
            env.close()
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_reset_pose_is_the_pre_grasp_of_pybullet():
    """Both backends put the hands in the same pose for a seed: the same joint angles, palm and fingertips."""
    envs = [_make(backend) for backend in ("pybullet", "mujoco")]
    try:
        obs = [env.reset(seed=3, options={"bottle": 2})[0] for env in envs]
        np.testing.assert_allclose(obs[0]["joint_pos"], obs[1]["joint_pos"], atol=1e-5)
        np.testing.assert_allclose(obs[0]["object_state"], obs[1]["object_state"], atol=1e-5)
        palms = [env.scene.left.palm_centre() for env in envs]
        np.testing.assert_allclose(palms[0], palms[1], atol=1e-4)
        tips = [env.scene.right_fingertips(env.scene.right.joint_state()[0]) for env in envs]
        np.testing.assert_allclose(tips[0], tips[1], atol=1e-4)
    finally:
        for env in envs:
            env.close()


def test_stage1_bottle_stays_put_under_random_actions(mj_env):
    mj_env.reset(seed=0, options={"bottle": 1})
    start, _ = mj_env.scene.bottle_pose()
    rng = np.random.default_rng(1)
    for _ in range(20):
        mj_env.step(rng.uniform(-1, 1, 46))
    assert np.linalg.norm(mj_env.scene.bottle_pose()[0] - start) < 0.002


def test_stage2_bottle_tips_when_pushed_and_nothing_holds_it():
    env = _make(stage=2)
    try:
        env.reset(seed=0, options={"bottle": 0})
        scene = env.scene
        _hands_away(scene)
        scene.d.xfrc_applied[scene.bottle_body, :3] = [-100.0, 0.0, 0.0]  # N, kept on until cleared
        terminated = False
        for _ in range(15):
            _, _, terminated, _, info = env.step(np.zeros(46))
            if terminated:
                break
        assert terminated and info["bottle_fell"]
    finally:
        env.close()


@pytest.mark.parametrize(("torque", "turns"), [(0.6 * CAP_FRICTION, False), (1.6 * CAP_FRICTION, True)])
def test_cap_friction_holds_a_torque_below_it(mj_env, torque, turns):
    """A torque below the cap's Coulomb friction leaves it (nearly) still for 1 s; one above it spins it.

    Above friction the net torque is 0.03 N·m on a cap of Izz = m r^2 / 2: it turns far more than 1 rad in
    1 s. Below, MuJoCo's friction constraint creeps; with the configured solref/solimp less than 0.02 rad.
    """
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    _hands_away(scene)
    scene.d.qfrc_applied[scene.cap_dadr] = torque
    try:
        for _ in range(15):  # 1 s at 15 Hz
            scene.step()
    finally:
        scene.d.qfrc_applied[:] = 0.0
    if turns:
        assert scene.cap_angle > 1.0
    else:
        assert abs(scene.cap_angle) < 0.02


def test_cap_spun_by_a_torque_is_unexplained_and_a_gait_twist_explained(mj_env):
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    _hands_away(scene)
    scene.d.qfrc_applied[scene.cap_dadr] = 0.08
    try:
        for _ in range(3):
            _, _, _, _, info = mj_env.step(np.zeros(46))
    finally:
        scene.d.qfrc_applied[:] = 0.0
    assert info["cap_angle"] > 1.0
    assert info["cap_angle_unexplained"] == pytest.approx(info["cap_angle"])
    assert info["explained_fraction"] < 0.01
    # The scripted gait on its best bottle: an honest twist, most of it explained.
    env = _make(init_joint_noise=0.0, init_base_noise=0.0)
    try:
        env.reset(seed=0, options={"bottle": 0})
        for action in backend_gait(env.cfg, 100):
            _, _, _, _, info = env.step(action)
        summary = info["episode_summary"]
        assert summary["cap_angle"] > 4.0 and summary["explained_fraction"] > 0.8
        assert summary["max_penetration"] < 0.005 and summary["max_contact_force"] < 20.0
        assert summary["honest_success"]
    finally:
        env.close()


def test_contact_normal_force_is_mujocos(mj_env):
    """The normal force the substep meter reads is the one mj_contactForce reports for that contact."""
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    press = np.zeros(46)
    press[[3, 6]] = 0.3  # right FFJ2, MFJ2: press the first and middle fingers on the cap (harder rides over)
    for _ in range(3):
        mj_env.step(press)
    pairs, _ = scene._hand_bottle_pairs()
    assert len(pairs) > 0 and scene.geom_on_cap[pairs[:, 2]].any()
    forces = scene.meter.normal_forces(pairs[:, 0].tolist())
    wrench = np.zeros(6)
    for k, contact_id in enumerate(pairs[:, 0]):
        mujoco.mj_contactForce(scene.m, scene.d, int(contact_id), wrench)
        assert forces[k] == pytest.approx(wrench[0], rel=1e-9, abs=1e-12)


def test_hand_point_velocity_is_the_rate_of_change_of_its_position(mj_env):
    """A point fixed 1 cm off a finger link's origin, with two of the finger's joints and the left base
    moving: its velocity matches the finite difference of its position over a 1e-6 s step (an earlier
    version offset mj_objectVelocity's centre-of-mass velocity from the link origin and missed by w x r).
    The velocity of the bookkeeping's reference (``tests/reference_bookkeeping.py``), which the scene's
    meter matches to the bit (``tests/test_substeps.py``)."""
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    m, d = scene.m, scene.d
    bodies = np.array([m.body("rh_ffmiddle").id, m.body("lh_mfdistal").id])
    d.qvel[:] = 0.0
    for name, speed in (("rh_FFJ3", 2.0), ("rh_FFJ2", -3.0), ("lh_MFJ2", 1.5), ("lh_BASE_YAW", 0.8)):
        d.qvel[m.joint(name).dofadr[0]] = speed
    mujoco.mj_forward(m, d)
    offset = np.array([0.01, -0.004, 0.006])  # [3] in each link's frame

    def points() -> np.ndarray:
        return np.stack([d.xpos[b] + d.xmat[b].reshape(3, 3) @ offset for b in bodies])  # [2, 3]

    before = points()
    velocity = reference.point_velocities(scene, bodies, before)
    dt, qpos = 1e-6, d.qpos.copy()
    mujoco.mj_integratePos(m, d.qpos, d.qvel, dt)
    mujoco.mj_kinematics(m, d)
    finite = (points() - before) / dt
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    assert np.abs(finite).max() > 0.05  # the points do move
    np.testing.assert_allclose(velocity, finite, atol=1e-5)


def test_pressing_finger_force_matches_its_motor_torque(mj_env):
    """A finger pressed on the cap at rest: its contact forces' torque about the MCP (J2) axis balances the
    saturated J2 motor (0.4 N·m), within 20 %. Lever arms from MuJoCo's joint anchor and axis, forces
    from the contact frames (normal and friction)."""
    scene = mj_env.scene
    mj_env.reset(seed=0, options={"bottle": 0})
    press = np.zeros(46)
    press[3] = 1.0  # FFJ2 of the right hand
    for _ in range(6):
        mj_env.step(press)
    m, d = scene.m, scene.d
    j2 = m.joint("rh_FFJ2")
    anchor, axis = d.xanchor[j2.id], d.xaxis[j2.id]
    finger = {m.body(f"rh_ff{link}").id for link in ("proximal", "middle", "distal")}
    torque, wrench = 0.0, np.zeros(6)
    for i in range(d.ncon):
        contact = d.contact[i]
        bodies = m.geom_bodyid[contact.geom]
        if not finger & set(bodies):
            continue
        mujoco.mj_contactForce(m, d, i, wrench)
        force = contact.frame.reshape(3, 3).T @ wrench[:3]  # world force on geom2 from geom1
        if bodies[0] in finger:
            force = -force  # the force on the finger
        torque += float(np.cross(contact.pos - anchor, force) @ axis)
    motor = float(d.actuator_force[m.actuator("rh_FFJ2").id])
    assert abs(motor) == pytest.approx(scene.phys.finger_force, rel=0.02)  # saturated
    assert abs(torque) == pytest.approx(abs(motor), rel=0.2)


def test_coupled_distal_joints_follow_j1(mj_env):
    mj_env.reset(seed=0, options={"bottle": 3})
    rng = np.random.default_rng(2)
    for _ in range(10):
        mj_env.step(rng.uniform(-1, 1, 46))
    for side in (mj_env.scene.right, mj_env.scene.left):
        q, _ = side.joint_state()
        for j0, j1 in COUPLED_JOINTS.items():
            assert q[JOINT_NAMES.index(j0)] == pytest.approx(q[JOINT_NAMES.index(j1)], abs=0.03)


def test_random_actions_succeed_never_nor_penetrate(mj_env):
    rng = np.random.default_rng(5)
    worst = 0.0
    for episode in range(3):
        mj_env.reset(seed=episode)
        for _ in range(100):
            obs, reward, terminated, truncated, info = mj_env.step(rng.uniform(-1, 1, 46))
            assert np.isfinite(reward) and not info["physics_error"]
            if terminated or truncated:
                break
        summary = info["episode_summary"]
        assert not summary["success"]
        worst = max(worst, summary["max_penetration"])
    assert worst < 0.005


def test_user_mesh_bottle_goes_through_the_mujoco_path(tmp_path, make_cylinder_bottle):
    bottle = load_bottle_from_files(*make_cylinder_bottle(tmp_path, 0.03, 0.10, 0.015, 0.02), name="user")
    assert bottle.body_collision is None  # a user body collides as its convex hull
    scene = MujocoScene(_config().env, 2, [bottle])
    try:
        scene.load_bottle(0)
        scene.reset(np.random.default_rng(0))
        start, _ = scene.bottle_pose()
        for _ in range(5):
            scene.apply_action(np.zeros(46))
            scene.step()
        # The hull stands on the table: the free bottle neither sinks nor falls.
        assert abs(scene.bottle_pose()[0][2] - start[2]) < 0.002
        assert scene.m.geom("body_hull").type == mujoco.mjtGeom.mjGEOM_MESH
    finally:
        scene.close()


def _bottle_mask_pybullet(env, size: int) -> np.ndarray:
    cam = env.camera
    view = p.computeViewMatrix(cam.eye.tolist(), cam.target.tolist(), cam.up.tolist())
    proj = p.computeProjectionMatrixFOV(cam.fov_deg, 1.0, NEAR, FAR)
    _, _, _, _, seg = p.getCameraImage(
        size, size, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=env.scene.client
    )
    return np.asarray(seg).reshape(size, size) == env.scene.bottle_id


def _bottle_mask_mujoco(env, size: int) -> np.ndarray:
    """The bottle's pixels in MuJoCo's own renderer (``env.mujoco.renderer: mujoco``)."""
    scene = env.scene
    renderer = mujoco.Renderer(scene.m, size, size)
    try:
        renderer.enable_segmentation_rendering()
        renderer.update_scene(scene.d, camera="head")
        seg = renderer.render()  # [size, size, 2]: object id, object type
    finally:
        renderer.close()
    geoms = seg[..., 0].clip(0)
    bottle = np.isin(scene.m.geom_bodyid[geoms], [scene.bottle_body, scene.m.body("cap").id])
    return (seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM) & bottle


def test_head_camera_sees_the_same_bottle_on_both_backends():
    """Same pose and intrinsics: the bottle's pixels agree (measured IoU 0.88 at 64 px, 0.92 at 128, 0.96 at
    224: the masks differ by half-pixel edges)."""
    size = 128
    envs = [_make(backend, obs_keys=("joint_pos",)) for backend in ("pybullet", "mujoco")]
    try:
        for env in envs:
            env.reset(seed=0, options={"bottle": 0})
        a, b = _bottle_mask_pybullet(envs[0], size), _bottle_mask_mujoco(envs[1], size)
        assert a.sum() > 50  # the bottle is in view
        assert (a & b).sum() / (a | b).sum() >= 0.9
    finally:
        for env in envs:
            env.close()


def test_tinyrenderer_draws_the_mujoco_state_as_pybullet_draws_its_own():
    """At reset both backends hold the same pose: PyBullet's picture and TinyRenderer's of the MuJoCo state
    agree pixel for pixel but for anti-aliasing-free edges (mean difference under 1 of 255)."""
    envs = [_make(backend, obs_keys=("rgb",), image_size=64) for backend in ("pybullet", "mujoco")]
    try:
        assert envs[1].cfg.mujoco.renderer == "tinyrenderer"
        images = [env.reset(seed=0, options={"bottle": 2})[0]["rgb"].astype(float) for env in envs]
        assert np.abs(images[0] - images[1]).mean() < 1.0
    finally:
        for env in envs:
            env.close()


def test_bad_backend_name_is_refused_with_its_key():
    data = to_dict(load_config(FINGERTIP_TASK))
    data["env"]["backend"] = "bullet"
    with pytest.raises(ConfigError, match=r"'env\.backend'.*pybullet.*mujoco"):
        config_from_dict(data)


def test_bottle_set_is_shared(mj_env):
    cfg = load_config(FINGERTIP_TASK)
    assert [b.name for b in mj_env.scene.bottles] == [
        b.name for b in make_bottle_set(cfg.bottles.seed, cfg.bottles.count)
    ]


def _spin_bottle_hands_away(env: BimanualBottleCapEnv, angle: float) -> None:
    """Turn the stage-2 bottle ``angle`` rad about its upright axis, both hands lifted off it."""
    scene = env.scene
    if env.cfg.backend == "mujoco":
        _hands_away(scene)
        qpos = scene.d.qpos[scene.free_qadr + 3 : scene.free_qadr + 7]
        qpos[:] = [np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)]  # w, x, y, z
        mujoco.mj_forward(scene.m, scene.d)
        return
    c = scene.client
    for body in (scene.right.body, scene.left.body):
        p.resetBasePositionAndOrientation(body, [0.0, 0.0, 1.5], [0, 0, 0, 1], physicsClientId=c)
    pos, _ = p.getBasePositionAndOrientation(scene.bottle_id, physicsClientId=c)
    spun = [0.0, 0.0, np.sin(angle / 2), np.cos(angle / 2)]  # x, y, z, w
    p.resetBasePositionAndOrientation(scene.bottle_id, pos, spun, physicsClientId=c)


@pytest.mark.parametrize("backend", ["pybullet", "mujoco"])
def test_stage2_a_bottle_spun_about_its_axis_has_not_fallen(backend):
    """Spun 1.2 rad about its upright axis (1.2 rad of quaternion angle, over fall_tilt's 0.8), the bottle
    stands: no fall, no termination; its tilt reads 0."""
    env = _make(backend, stage=2)
    try:
        env.reset(seed=0, options={"bottle": 0})
        _spin_bottle_hands_away(env, 1.2)
        _, _, terminated, _, info = env.step(np.zeros(46))
        assert not terminated and not info["bottle_fell"] and info["bottle_tilt"] < 0.01
    finally:
        env.close()


def test_every_hand_contact_takes_the_skins_impedance_and_the_rest_stay_stiff():
    """A soft skin (``skin_solimp``) is every contact's with a hand (hand-cap through the cap's priority,
    hand-body and hand-table through ``solmix``, to 0.1 %); contacts without a hand and the J0/J1 coupling
    keep ``contact_solimp``."""
    skin, stiff = [0.5, 0.99, 0.004], [0.95, 0.99, 0.001]
    cfg = load_config(BASE_PROFILE.parent / "pinch_wrap_mujoco.yaml")
    mj = dataclasses.replace(cfg.env.mujoco, skin_solimp=skin, contact_solimp=stiff)
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, mujoco=mj))
    env = BimanualBottleCapEnv(stage=2, obs_keys=("joint_pos",), config=cfg)
    try:
        env.reset(seed=0, options={"bottle": 0})
        actions = scripted_actions(env)
        m, d = env.scene.m, env.scene.d
        seen = {"hand": 0, "other": 0}
        for t in range(6):
            env.step(actions[t])
            for c in d.contact[: d.ncon]:
                hand = any(m.geom_contype[g] in (1, 2) for g in (c.geom1, c.geom2))
                seen["hand" if hand else "other"] += 1
                np.testing.assert_allclose(c.solimp[:3], skin if hand else stiff, atol=1e-3)
        assert seen["hand"] > 0 and seen["other"] > 0  # the pinch and the wrap touch, the bottle stands
        assert m.neq > 0
        np.testing.assert_allclose(m.eq_solimp[:, :3], np.tile(stiff, (m.neq, 1)))
    finally:
        env.close()
