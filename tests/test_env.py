"""The gymnasium environment: spaces, determinism, the two stages, honesty and tactile in the running sim.

Kept small for a 2-core machine: state observations except where rgb is the subject, 32 px images, short
episodes, and fresh environments only where a test changes the physics (they take ~0.1 s to build).
"""

import dataclasses
import math
import warnings

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest
from gymnasium.utils.env_checker import check_env

import vtao_lib
from vtao_lib.config import load_config
from vtao_lib.sim.camera import EYE
from vtao_lib.sim.env import BimanualBottleCapEnv
from vtao_lib.study import BASE_PROFILE

STATE_KEYS = ("tactile", "joint_pos", "joint_vel", "object_state")
IMAGE = 32
# Sensor indices of the documented layout (hand_model: 0 palm, 1-4 knuckles, 5-7 thumb, 8-10 ff, 11-13 mf,
# 14-16 rf, 17-19 lf; the right hand's 20 first, then the left hand's).
FF_DISTAL, MF_DISTAL = 10, 13
# Right-hand action components, in ACTUATED_JOINT_NAMES order (WRJ1, WRJ0, FFJ3, FFJ2, FFJ1, MFJ3, ...).
FF_FLEX, MF_FLEX = [3], [6]  # FFJ2, MFJ2 (MCP flexion) in the action
# The task on PyBullet from the fingertip and palm pre-grasps (the default profile runs MuJoCo from the pinch
# and the wrap): the study's base profile, whose env is the one these tests were written for.
PYBULLET_TASK = BASE_PROFILE


def _make(**kw) -> BimanualBottleCapEnv:
    kw.setdefault("obs_keys", STATE_KEYS)
    kw.setdefault("image_size", IMAGE)
    kw.setdefault("config", load_config(PYBULLET_TASK))
    return BimanualBottleCapEnv(**kw)


@pytest.fixture(scope="module")
def state_env():
    """Stage 1, every bottle, state observations; tests reset it and leave its physics as they found it."""
    env = _make(bottles="all")
    yield env
    env.close()


@pytest.fixture(scope="module")
def rgb_env():
    env = _make(obs_keys=("rgb", "tactile", "joint_pos", "joint_vel", "object_state"))
    yield env
    env.close()


def _noise_free_config():
    cfg = load_config(PYBULLET_TASK)
    env = dataclasses.replace(cfg.env, init_joint_noise=0.0, init_base_noise=0.0)
    return dataclasses.replace(cfg, env=env)


def _link_index(body: int, name: str, client: int) -> int:
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        if p.getJointInfo(body, j, physicsClientId=client)[12].decode() == name:
            return j
    raise KeyError(name)


def _move_hands_away(env: BimanualBottleCapEnv) -> None:
    """Put both hands' roots half a metre away from the bottle, on either side."""
    c = env.scene.client
    for body, y in ((env.scene.right.body, -0.8), (env.scene.left.body, 0.8)):
        p.resetBasePositionAndOrientation(body, [0.0, y, 0.5], [0, 0, 0, 1], physicsClientId=c)


def _cap_yaw(env: BimanualBottleCapEnv) -> float:
    """World yaw of the cap link, straight from PyBullet (the bottle stands upright in stage 1)."""
    state = p.getLinkState(
        env.scene.bottle_id, 0, computeForwardKinematics=1, physicsClientId=env.scene.client
    )
    return p.getEulerFromQuaternion(state[5])[2]


# ----- spaces ----------------------------------------------------------------------------------------------
def test_spaces_and_dtypes(rgb_env):
    env = rgb_env
    assert isinstance(env.action_space, gym.spaces.Box)
    assert env.action_space.shape == (46,) and env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, -1.0)
    np.testing.assert_array_equal(env.action_space.high, 1.0)
    expected = {
        "rgb": ((IMAGE, IMAGE, 3), np.uint8),
        "tactile": ((40,), np.float32),
        "joint_pos": ((48,), np.float32),
        "joint_vel": ((48,), np.float32),
        "object_state": ((9,), np.float32),
    }
    assert set(env.observation_space.spaces) == set(expected)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(3):
        for key, (shape, dtype) in expected.items():
            assert env.observation_space[key].shape == shape and env.observation_space[key].dtype == dtype
            assert obs[key].shape == shape and obs[key].dtype == dtype, key
        assert set(np.unique(obs["tactile"])) <= {0.0, 1.0}
        assert env.observation_space.contains(obs)
        obs, *_ = env.step(rng.uniform(-1, 1, 46).astype(np.float32))
    image = obs["rgb"]
    assert image.std() > 5.0  # a scene, not a blank frame


@pytest.mark.parametrize("size", [16, 48])
def test_rgb_has_the_requested_size(size):
    env = _make(obs_keys=("rgb",), image_size=size)
    try:
        obs, _ = env.reset(seed=0)
        assert obs["rgb"].shape == (size, size, 3) and obs["rgb"].dtype == np.uint8
        assert env.observation_space["rgb"].shape == (size, size, 3)
    finally:
        env.close()


def test_keys_not_asked_for_are_absent_and_nothing_renders(monkeypatch):
    def no_render(*args, **kwargs):
        raise AssertionError("rendered without 'rgb' in obs_keys")

    monkeypatch.setattr(p, "getCameraImage", no_render)
    env = _make(obs_keys=("joint_pos", "tactile"))
    try:
        obs, _ = env.reset(seed=0)
        assert set(obs) == {"joint_pos", "tactile"} == set(env.observation_space.spaces)
        obs, *_ = env.step(np.zeros(46))
        assert set(obs) == {"joint_pos", "tactile"}
    finally:
        env.close()
    # The patch does catch a render: an env with rgb trips it.
    env = _make(obs_keys=("rgb",))
    try:
        with pytest.raises(AssertionError, match="rendered"):
            env.reset(seed=0)
    finally:
        env.close()


def test_base_pose_key():
    env = _make(obs_keys=("base_pose",))
    try:
        obs, _ = env.reset(seed=0)
        assert obs["base_pose"].shape == (6,) and obs["base_pose"].dtype == np.float32
        assert np.all(np.abs(obs["base_pose"][:3]) <= load_config(PYBULLET_TASK).env.init_base_noise + 1e-6)
    finally:
        env.close()


def test_object_state_at_reset(state_env):
    obs, info = state_env.reset(seed=0, options={"bottle": 4})
    bottle = state_env.scene.bottle
    # The bottle frame sits at the world origin: its distance from the camera is |EYE|, and it is in front.
    position = obs["object_state"][:3]
    assert np.linalg.norm(position) == pytest.approx(np.linalg.norm(EYE), abs=1e-5)
    assert position[2] > 0
    # Width, height (cap included), depth of a bottle of revolution.
    size = [2 * bottle.body_radius, bottle.body_height + bottle.cap_height, 2 * bottle.body_radius]
    np.testing.assert_allclose(obs["object_state"][6:], size, atol=1e-5)
    assert info["bottle"] == 4


# ----- determinism and the gymnasium contract -------------------------------------------------------------
def _rollout(env, seed: int, actions: np.ndarray):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, info))
    return out


def _assert_same(a, b):
    for (obs_a, r_a, info_a), (obs_b, r_b, info_b) in zip(a, b, strict=True):
        assert obs_a.keys() == obs_b.keys()
        for key in obs_a:
            np.testing.assert_array_equal(obs_a[key], obs_b[key], err_msg=key)
        assert r_a == r_b
        assert info_a == info_b


def test_same_seed_same_actions_same_episode():
    actions = np.random.default_rng(7).uniform(-1, 1, (12, 46))
    keys = ("rgb",) + STATE_KEYS
    envs = [_make(obs_keys=keys), _make(obs_keys=keys)]
    try:
        runs = [_rollout(env, 11, actions) for env in envs]
        _assert_same(*runs)
        # A different seed gives a different start.
        other, _ = envs[0].reset(seed=12)
        assert not np.array_equal(other["joint_pos"], runs[0][0][0]["joint_pos"])
    finally:
        for env in envs:
            env.close()


@pytest.mark.parametrize("backend", ["mujoco", "pybullet"])
def test_an_episode_does_not_depend_on_the_previous_one(backend):
    """A used env (an episode that pressed the cap) replays a seed exactly as a fresh one does. PyBullet
    needs its world rebuilt for it: with every joint and body state reset, it kept solver state that made
    the next episode drift up to 57 mrad within these 8 steps."""
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (8, 46))
    cfg = load_config(PYBULLET_TASK)
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, backend=backend))
    fresh, used = _make(bottles="all", config=cfg), _make(bottles="all", config=cfg)
    try:
        reference = _rollout(fresh, 5, actions)
        used.reset(seed=5)
        press = np.zeros(46)
        press[FF_FLEX + MF_FLEX] = 0.5
        for _ in range(6):
            used.step(press)
        _assert_same(reference, _rollout(used, 5, actions))
    finally:
        fresh.close()
        used.close()


def test_gymnasium_env_checker():
    env = gym.make(vtao_lib.ENV_ID, image_size=IMAGE)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the unbounded boxes of joint_vel and object_state
            check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


def test_truncation_after_episode_length():
    env = _make(obs_keys=("joint_pos",), episode_length=3)
    try:
        env.reset(seed=0)
        flags = [env.step(np.zeros(46))[3] for _ in range(3)]
        assert flags == [False, False, True]
    finally:
        env.close()


# ----- the two stages -------------------------------------------------------------------------------------
@pytest.mark.parametrize("stage", [1, 2])
def test_bottle_fixed_in_stage1_free_in_stage2(stage):
    env = _make(stage=stage)
    try:
        env.reset(seed=0, options={"bottle": 0})
        scene, c = env.scene, env.scene.client
        start, _ = scene.bottle_pose()
        fell = False
        for _ in range(10):
            com, _ = p.getBasePositionAndOrientation(scene.bottle_id, physicsClientId=c)
            p.applyExternalForce(scene.bottle_id, -1, [-100.0, 0, 0], com, p.WORLD_FRAME, physicsClientId=c)
            _, _, terminated, _, info = env.step(np.zeros(46))
            fell |= info["bottle_fell"]
            if terminated:
                break
        moved = float(np.linalg.norm(scene.bottle_pose()[0] - start))
        if stage == 1:
            assert moved < 1e-9 and not fell and not terminated
        else:
            assert moved > 0.05
            assert fell and terminated  # pushed beyond fall_distance (0.15 m) or tipped over
    finally:
        env.close()


def test_stage1_reward_terms_at_the_pre_grasp():
    env = _make(config=_noise_free_config(), bottles="all")
    try:
        for bottle in (0, 7, 13):
            env.reset(seed=0, options={"bottle": bottle})
            b = env.scene.bottle
            _, reward, _, _, info = env.step(np.zeros(46))
            terms = info["reward_terms"]
            assert set(terms) == {
                "left_distance",
                "left_contact",
                "right_angle",
                "right_speed",
                "right_approach",
            }
            assert reward == pytest.approx(sum(terms.values()))
            # The palm faces the body 6 cm off its surface, 1 cm behind its axis: hypot(0.01, r + 0.06).
            d_h2b = math.hypot(0.01, b.body_radius + 0.06)
            assert terms["left_distance"] == pytest.approx(-5.0 * d_h2b, abs=5e-3)
            assert terms["right_angle"] == pytest.approx(0.0, abs=1e-3)
    finally:
        env.close()


def test_stage2_reward_terms_at_the_pre_grasp():
    env = _make(stage=2, config=_noise_free_config())
    try:
        _, info0 = env.reset(seed=0, options={"bottle": 2})
        assert info0["reward_terms"] == {}
        _, reward, terminated, _, info = env.step(np.zeros(46))
        terms = info["reward_terms"]
        assert set(terms) == {
            "left_approach",
            "bottle_stability",
            "upright",
            "right_angle",
            "right_speed",
            "right_approach",
        }
        assert reward == pytest.approx(sum(terms.values()))
        # The target p_t is the initial palm 6 cm further along -y: d_h2t is 0.06 m at the start.
        assert terms["left_approach"] == pytest.approx(math.exp(-5 * 0.06), abs=0.01)
        assert terms["bottle_stability"] == pytest.approx(1.0, abs=1e-3)  # the bottle stands where it was
        assert terms["upright"] == pytest.approx(1.0, abs=1e-3)
        assert not terminated
    finally:
        env.close()


# ----- bounded behaviour under random actions --------------------------------------------------------------
def test_reset_pose_does_not_penetrate_the_bottle(state_env):
    scene, c = state_env.scene, state_env.scene.client
    for bottle in (0, 2, 10):
        for seed in range(8):
            state_env.reset(seed=seed, options={"bottle": bottle})
            for hand in (scene.right, scene.left):
                points = p.getClosestPoints(hand.body, scene.bottle_id, 0.0, physicsClientId=c)
                assert all(pt[8] >= 0.0 for pt in points), (bottle, seed, hand.side)


def test_random_actions_neither_spin_the_cap_nor_penetrate(state_env):
    state_env.action_space.seed(0)
    for seed in (0, 1, 2):
        state_env.reset(seed=seed)
        for _ in range(70):
            _, _, terminated, truncated, info = state_env.step(state_env.action_space.sample())
            assert abs(info["cap_angle"]) < 4.0
            assert not info["success"] and not info["physics_error"]
            if terminated or truncated:
                break
        assert info["episode_max_penetration"] <= 0.005


# ----- honesty in the running sim -------------------------------------------------------------------------
def _spin_cap_without_hands(omega: float, steps: int):
    """Spin the cap with a joint motor while both hands are far away; returns infos and the cap's yaw."""
    env = _make(obs_keys=("tactile",))
    try:
        env.reset(seed=0, options={"bottle": 1})
        _move_hands_away(env)
        scene = env.scene
        p.setJointMotorControl2(
            scene.bottle_id,
            0,
            p.VELOCITY_CONTROL,
            targetVelocity=omega,
            force=1.0,
            physicsClientId=scene.client,
        )
        yaws, infos, tactile = [_cap_yaw(env)], [], []
        for _ in range(steps):
            obs, _, _, _, info = env.step(np.zeros(46))
            infos.append(info)
            yaws.append(_cap_yaw(env))
            tactile.append(obs["tactile"])
        return infos, np.unwrap(yaws) - yaws[0], np.array(tactile)
    finally:
        env.close()


@pytest.fixture(scope="module")
def hand_free_spin():
    return _spin_cap_without_hands(8.0, 30)  # 8 rad in 1 s


def test_cap_angle_accumulates_across_full_turns(hand_free_spin):
    infos, turned, _ = hand_free_spin
    angles = np.array([info["cap_angle"] for info in infos])
    np.testing.assert_allclose(angles, turned[1:], atol=1e-6)
    assert angles[-1] > 2 * math.pi
    assert np.all(np.diff(angles) > 0)


def test_hand_free_rotation_is_unexplained(hand_free_spin):
    infos, _, tactile = hand_free_spin
    last = infos[-1]
    assert not tactile.any()
    assert last["cap_angle_explained"] == pytest.approx(0.0, abs=1e-9)
    assert last["cap_angle_unexplained"] == pytest.approx(last["cap_angle"])
    assert last["explained_fraction"] == pytest.approx(0.0, abs=1e-9)
    assert last["success"] and not last["honest_success"]  # > 4 rad, but nothing on the cap turned it
    assert last["reward_terms"]["right_speed"] == 0.0  # no contact
    assert last["reward_terms"]["right_angle"] == pytest.approx(0.5 * 4.0)
    assert last["episode_peak_cap_speed"] == pytest.approx(8.0, rel=0.01)


def test_hand_free_rotation_backwards_is_unexplained():
    infos, turned, _ = _spin_cap_without_hands(-6.0, 12)
    last = infos[-1]
    assert last["cap_angle"] == pytest.approx(turned[-1], abs=1e-6)
    assert last["cap_angle"] < -1.0
    assert last["cap_angle_unexplained"] == pytest.approx(last["cap_angle"])
    assert last["cap_angle_explained"] == pytest.approx(0.0, abs=1e-9)


def test_still_cap_is_fully_explained(state_env):
    state_env.reset(seed=1, options={"bottle": 3})
    for _ in range(30):
        _, _, _, _, info = state_env.step(np.zeros(46))
    assert abs(info["cap_angle"]) < 0.01
    assert info["explained_fraction"] == pytest.approx(1.0, abs=0.01)
    assert abs(info["cap_angle_unexplained"]) < 1e-3
    assert info["episode_max_penetration"] <= 0.005


# ----- tactile ----------------------------------------------------------------------------------------------
def test_tactile_turns_on_when_pressed_and_off_when_lifted(state_env):
    env = state_env
    obs, _ = env.reset(seed=0, options={"bottle": 0})
    scene, c = env.scene, env.scene.client
    assert not obs["tactile"][:20].any()  # the right hand starts clear of the cap
    threshold = load_config(PYBULLET_TASK).env.tactile_threshold
    links = {
        FF_DISTAL: _link_index(scene.right.body, "rh_ffdistal", c),
        MF_DISTAL: _link_index(scene.right.body, "rh_mfdistal", c),
    }
    press = np.zeros(46)
    press[FF_FLEX + MF_FLEX] = 0.5  # flex the first and middle fingers toward the palm, into the cap
    pressed = []
    for _ in range(3):
        obs, *_ = env.step(press)
        for sensor, link in links.items():
            force = sum(
                pt[9]
                for pt in p.getContactPoints(
                    scene.right.body, scene.bottle_id, linkIndexA=link, physicsClientId=c
                )
            )
            assert obs["tactile"][sensor] == float(force > threshold), sensor
            if force > threshold:
                pressed.append(sensor)
    assert pressed, "neither fingertip pressed the cap"
    # Lift the right hand 15 cm: every right-hand sensor goes off.
    root, rotation = scene.right.root_frame()
    scene.right.set_root_pose(root + np.array([0.0, 0.0, 0.15]), rotation)
    obs, *_ = env.step(np.zeros(46))
    assert not p.getContactPoints(scene.right.body, scene.bottle_id, physicsClientId=c)
    assert not obs["tactile"][:20].any()


def test_tactile_threshold_is_the_configured_one():
    cfg = load_config(PYBULLET_TASK)
    numb = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, tactile_threshold=1e3))  # 1 kN
    env = _make(config=numb)
    try:
        env.reset(seed=0, options={"bottle": 0})
        press = np.zeros(46)
        press[FF_FLEX + MF_FLEX] = 0.5
        obs, *_ = env.step(press)  # the press of the test above, which the default threshold feels
        assert p.getContactPoints(env.scene.right.body, env.scene.bottle_id, physicsClientId=env.scene.client)
        assert not obs["tactile"].any()
    finally:
        env.close()


# ----- argument checks --------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"stage": 0}, "stage"),
        ({"stage": 3}, "stage"),
        ({"obs_keys": ("rgb", "depth")}, "obs_keys"),
        ({"bottles": [3, 99]}, "bottles"),
        ({"bottles": [-1]}, "bottles"),
        ({"bottles": "favourites"}, "bottles"),
        ({"image_size": 8}, "image_size"),
        ({"image_size": 2048}, "image_size"),
        ({"render_mode": "human"}, "render_mode"),
        ({"bottles": []}, "bottles"),
        ({"episode_length": 0}, "episode_length"),
        ({"image_size": 64.7}, "image_size"),
        ({"obs_keys": ()}, "obs_keys"),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        _make(**kwargs)


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.full(46, np.nan), "action: expected finite values, got nan at index 0"),
        (np.r_[np.zeros(45), np.inf], "action: expected finite values, got inf at index 45"),
        (np.zeros(40), r"action: expected shape \(46,\), got \(40,\)"),
    ],
)
def test_bad_actions_are_refused_not_simulated(action, message):
    env = _make(obs_keys=("joint_pos",))
    try:
        env.reset(seed=0)
        with pytest.raises(ValueError, match=message):
            env.step(action)
        assert env.t == 0  # nothing reached the physics
    finally:
        env.close()


def test_bad_bottle_option_on_reset():
    env = _make(bottles=[0, 1])
    try:
        with pytest.raises(ValueError, match="bottle"):
            env.reset(seed=0, options={"bottle": 5})
        _, info = env.reset(seed=0, options={"bottle": 1})
        assert info["bottle"] == 1
    finally:
        env.close()


def test_bottle_selection_respected():
    env = _make(bottles="unseen", obs_keys=("joint_pos",))
    try:
        chosen = {env.reset(seed=s)[1]["bottle"] for s in range(12)}
        assert chosen <= set(load_config(PYBULLET_TASK).bottles.unseen) and len(chosen) > 1
    finally:
        env.close()


def test_user_bottles_join_the_env_after_the_procedural_set(tmp_path, make_cylinder_bottle):
    from vtao_lib.assets.bottles import load_bottle_from_files

    body, cap = make_cylinder_bottle(tmp_path, 0.033, 0.12, 0.016, 0.02)
    for selection, ids in (
        (tmp_path, [15]),
        ([2, load_bottle_from_files(body, cap, "u")], [2, 15]),
    ):
        env = _make(bottles=selection, obs_keys=("object_state",))
        try:
            assert env.bottle_ids == ids
            obs, info = env.reset(seed=0, options={"bottle": 15})
            assert info["bottle"] == 15
            assert obs["object_state"][6:] == pytest.approx(
                [0.066, 0.14, 0.066], abs=1e-6
            )  # width, height, depth
        finally:
            env.close()
