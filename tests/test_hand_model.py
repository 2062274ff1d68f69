"""Shadow Hand table, numpy FK and generated URDFs (checked against PyBullet)."""

import time
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
import pytest

from vtao_lib.assets import hand_model as hm
from vtao_lib.assets.hand_urdf import hand_urdf, write_hand_urdf

SIDES = ("right", "left")


def _random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 24) joint angles uniformly within the limits."""
    return rng.uniform(hm.JOINT_LIMITS[:, 0], hm.JOINT_LIMITS[:, 1], size=(n, len(hm.JOINT_NAMES)))


def _pose(pos, quat_xyzw) -> np.ndarray:
    """(4, 4) transform from a PyBullet position and (x, y, z, w) quaternion."""
    t = np.eye(4)
    t[:3, :3] = np.reshape(p.getMatrixFromQuaternion(quat_xyzw), (3, 3))
    t[:3, 3] = pos
    return t


@pytest.fixture(scope="module")
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


@pytest.fixture(scope="module", params=[(s, fb) for s in SIDES for fb in (False, True)], ids=str)
def hand(request, client, tmp_path_factory):
    """(side, floating_base, body id, {joint name without prefix: index}) of a loaded URDF."""
    side, floating = request.param
    path = write_hand_urdf(side, tmp_path_factory.mktemp("urdf") / f"{side}.urdf", floating_base=floating)
    body = p.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
    prefix = hm.SIDE_PREFIX[side]
    joints = {}
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        info = p.getJointInfo(body, j, physicsClientId=client)
        name, link = info[1].decode(), info[12].decode()
        assert name.startswith(prefix) and link.startswith(prefix)
        joints[name.removeprefix(prefix)] = (j, info)
    return side, floating, body, joints


def _base_link_frame(body: int, client: int) -> np.ndarray:
    """(4, 4) base link frame: PyBullet reports the base centre-of-mass frame instead."""
    com = _pose(*p.getBasePositionAndOrientation(body, physicsClientId=client))
    local = _pose(*p.getDynamicsInfo(body, -1, physicsClientId=client)[3:5])
    return com @ np.linalg.inv(local)


def _base_pose(values: np.ndarray) -> np.ndarray:
    """(6,) base joint values -> (4, 4) forearm pose Trans(x, y, z) Rx(roll) Ry(pitch) Rz(yaw)."""
    x, y, z, roll, pitch, yaw = values
    rx = _pose((0, 0, 0), p.getQuaternionFromEuler((roll, 0, 0)))
    ry = _pose((0, 0, 0), p.getQuaternionFromEuler((0, pitch, 0)))
    rz = _pose((0, 0, 0), p.getQuaternionFromEuler((0, 0, yaw)))
    t = rx @ ry @ rz
    t[:3, 3] = (x, y, z)
    return t


def test_names_and_table():
    assert len(hm.JOINT_NAMES) == 24 and len(set(hm.JOINT_NAMES)) == 24
    assert len(hm.ACTUATED_JOINT_NAMES) == 20
    assert hm.ACTUATED_JOINT_NAMES == tuple(n for n in hm.JOINT_NAMES if n not in hm.COUPLED_JOINTS)
    assert all(a in hm.ACTUATED_JOINT_NAMES for a in hm.COUPLED_JOINTS.values())
    assert hm.JOINT_LIMITS.shape == (24, 2) and np.all(hm.JOINT_LIMITS[:, 0] < hm.JOINT_LIMITS[:, 1])
    assert hm.BASE_JOINT_LIMITS.shape == (6, 2)
    for side in SIDES:
        links = hm.hand_links(side)
        assert tuple(s.joint for s in links[1:]) == hm.JOINT_NAMES
        assert tuple(s.name for s in links) == hm.LINK_NAMES
        assert all(np.isclose(np.linalg.norm(s.axis), 1.0) for s in links)
    assert len(set(hm.LINK_NAMES)) == 25


def test_tactile_and_fingertips():
    assert len(hm.TACTILE_SENSORS) == 20
    assert len({name for name, _ in hm.TACTILE_SENSORS}) == 20
    assert hm.TACTILE_SENSORS[0] == ("palm", ("palm", "lfmetacarpal"))
    tactile_links = [link for _, links in hm.TACTILE_SENSORS for link in links]
    assert len(tactile_links) == len(set(tactile_links))
    assert set(tactile_links) <= set(hm.LINK_NAMES)
    assert set(hm.FINGERTIP_LINKS) <= set(tactile_links)


def test_urdf_joints_and_limits(hand):
    side, floating, _, joints = hand
    names = list(joints)
    hand_names = names[6:] if floating else names
    assert tuple(hand_names) == hm.JOINT_NAMES
    assert all(joints[n][1][2] == p.JOINT_REVOLUTE for n in hm.JOINT_NAMES)
    limits = np.array([joints[n][1][8:10] for n in hm.JOINT_NAMES])
    np.testing.assert_allclose(limits, hm.JOINT_LIMITS, atol=1e-9)
    if floating:
        assert tuple(names[:6]) == hm.BASE_JOINT_NAMES
        kinds = [joints[n][1][2] for n in hm.BASE_JOINT_NAMES]
        assert kinds == [p.JOINT_PRISMATIC] * 3 + [p.JOINT_REVOLUTE] * 3
        base_limits = np.array([joints[n][1][8:10] for n in hm.BASE_JOINT_NAMES])
        np.testing.assert_allclose(base_limits, hm.BASE_JOINT_LIMITS, atol=1e-9)
    links = {info[12].decode().removeprefix(hm.SIDE_PREFIX[side]) for _, info in joints.values()}
    assert {link for _, ls in hm.TACTILE_SENSORS for link in ls} <= links


def test_fk_matches_pybullet(hand, client):
    side, floating, body, joints = hand
    rng = np.random.default_rng(0)
    base_limits = hm.BASE_JOINT_LIMITS
    for q in _random_q(rng, 8):
        base = rng.uniform(base_limits[:, 0], base_limits[:, 1]) if floating else np.zeros(6)
        values = dict(zip(hm.BASE_JOINT_NAMES, base, strict=True)) if floating else {}
        values.update(zip(hm.JOINT_NAMES, q, strict=True))
        for name, value in values.items():
            p.resetJointState(body, joints[name][0], value, physicsClientId=client)
        root = _base_link_frame(body, client) @ _base_pose(base)
        fk = hm.forward_kinematics(q, side)
        for name in hm.JOINT_NAMES:
            index, info = joints[name]
            state = p.getLinkState(body, index, computeForwardKinematics=True, physicsClientId=client)
            expected = np.linalg.inv(root) @ _pose(state[4], state[5])
            link = info[12].decode().removeprefix(hm.SIDE_PREFIX[side])
            np.testing.assert_allclose(fk[link][:3, 3], expected[:3, 3], atol=1e-5)
            np.testing.assert_allclose(fk[link][:3, :3], expected[:3, :3], atol=1e-5)


def test_left_is_mirror_of_right():
    q = _random_q(np.random.default_rng(1), 16)
    right, left = hm.forward_kinematics(q, "right"), hm.forward_kinematics(q, "left")
    for name in hm.LINK_NAMES:
        np.testing.assert_allclose(left[name][..., :3, 3], right[name][..., :3, 3] @ hm.MIRROR, atol=1e-12)
        np.testing.assert_allclose(
            left[name][..., :3, :3], hm.MIRROR @ right[name][..., :3, :3] @ hm.MIRROR, atol=1e-12
        )
    np.testing.assert_allclose(hm.keypoints(q, "left"), hm.keypoints(q, "right") @ hm.MIRROR, atol=1e-12)


def test_frame_conventions():
    q0 = np.zeros(24)
    for side, thumb_sign in (("right", 1.0), ("left", -1.0)):
        fk = hm.forward_kinematics(q0, side)
        np.testing.assert_allclose(fk["wrist"][:3, 3], (0, 0, 0.256), atol=1e-12)
        np.testing.assert_allclose(fk["palm"][:3, 3], (0, 0, 0.290), atol=1e-12)
        tip = hm.keypoints(q0, side)[hm.KEYPOINT_NAMES.index("mf_tip")]
        np.testing.assert_allclose(
            tip, (0.011 * thumb_sign, 0, 0.290 + 0.099 + 0.045 + 0.025 + 0.024 + 0.00705), atol=1e-12
        )
        assert np.sign(fk["thbase"][0, 3]) == np.sign(fk["ffknuckle"][0, 3]) == thumb_sign
        assert np.sign(fk["lfknuckle"][0, 3]) == -thumb_sign
        flexed = q0.copy()
        flexed[hm.JOINT_NAMES.index("FFJ2")] = 1.0
        bend = hm.forward_kinematics(flexed, side)["ffdistal"][:3, 3] - fk["ffdistal"][:3, 3]
        assert bend @ hm.PALM_NORMAL > 0.01


def test_fk_batch_shapes():
    q = _random_q(np.random.default_rng(2), 15).reshape(3, 5, 24)
    fk = hm.forward_kinematics(q, "right")
    assert set(fk) == set(hm.LINK_NAMES)
    assert all(t.shape == (3, 5, 4, 4) for t in fk.values())
    single = hm.forward_kinematics(q[2, 4], "right")
    for name in hm.LINK_NAMES:
        np.testing.assert_allclose(fk[name][2, 4], single[name], atol=1e-12)
    kp = hm.keypoints(q, "right")
    assert kp.shape == (3, 5, 21, 3) and len(hm.KEYPOINT_NAMES) == 21
    np.testing.assert_allclose(kp[..., 0, :], fk["palm"][..., :3, 3])
    np.testing.assert_allclose(kp[..., hm.KEYPOINT_NAMES.index("ff_distal"), :], fk["ffdistal"][..., :3, 3])
    with pytest.raises(ValueError):
        hm.forward_kinematics(np.zeros(20), "right")
    with pytest.raises(ValueError):
        hm.hand_links("middle")


def test_fk_is_fast():
    q = np.zeros(24)
    hm.forward_kinematics(q, "right")
    start = time.perf_counter()
    for _ in range(200):
        hm.forward_kinematics(q, "right")
    assert (time.perf_counter() - start) / 200 < 2e-3  # well under 0.3 ms on an idle machine


@pytest.mark.parametrize("side", SIDES)
@pytest.mark.parametrize("floating", [False, True])
def test_urdf_inertia_and_layout(side, floating):
    text = hand_urdf(side, floating_base=floating)
    lines = text.splitlines()
    assert len(lines) > 500 and max(len(line) for line in lines) < 200
    for link in ET.fromstring(text).iter("link"):
        mass = float(link.find("inertial/mass").get("value"))
        inertia = link.find("inertial/inertia")
        moments = np.array([float(inertia.get(k)) for k in ("ixx", "iyy", "izz")])
        assert 0.0 < mass <= 0.5
        assert np.all(moments > 0.0)
        assert np.all(2.0 * moments <= moments.sum() * (1 + 1e-9))  # triangle inequality


def test_write_is_atomic(tmp_path):
    path = write_hand_urdf("left", tmp_path / "sub" / "left.urdf", floating_base=True)
    assert path == tmp_path / "sub" / "left.urdf"
    assert [f.name for f in path.parent.iterdir()] == ["left.urdf"]
    assert path.read_text() == hand_urdf("left", floating_base=True)
