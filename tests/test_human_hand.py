"""Human hand model: FK against hand-worked values, proportions, mirror, capsules and glove sites."""

import numpy as np
import pytest

from vtao_lib.assets import hand_model as hm
from vtao_lib.data import human_hand as hh

N_JOINTS = len(hh.HUMAN_JOINT_NAMES)


def _random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 22) human joint angles uniformly within the limits."""
    return rng.uniform(hh.HUMAN_JOINT_LIMITS[:, 0], hh.HUMAN_JOINT_LIMITS[:, 1], size=(n, N_JOINTS))


def _q(**angles) -> np.ndarray:
    q = np.zeros(N_JOINTS)
    for name, value in angles.items():
        q[hh.HUMAN_JOINT_NAMES.index(name)] = value
    return q


def _kp(name: str) -> int:
    return hm.KEYPOINT_NAMES.index(name)


def test_joint_table():
    assert len(hh.HUMAN_JOINT_NAMES) == len(set(hh.HUMAN_JOINT_NAMES)) == 22
    assert hh.HUMAN_JOINT_LIMITS.shape == (22, 2)
    assert np.all(hh.HUMAN_JOINT_LIMITS[:, 0] < hh.HUMAN_JOINT_LIMITS[:, 1])


def test_rest_pose_by_hand():
    kp = hh.human_keypoints(np.zeros(N_JOINTS), "right")  # default proportions
    np.testing.assert_allclose(kp[0], [0.0, 0.0, 0.256 + 0.010])
    # Middle finger: MCP at (0.005, 0, 0.090) from keypoint 0, then 46 + 28 + 24 mm straight along +z.
    np.testing.assert_allclose(
        kp[_kp("mf_tip")], [0.005, 0.0, 0.266 + 0.090 + 0.046 + 0.028 + 0.024], atol=1e-12
    )
    np.testing.assert_allclose(kp[_kp("lf_proximal")], [-0.029, 0.0, 0.266 + 0.076], atol=1e-12)


def test_flexion_by_hand():
    theta = 0.7
    kp = hh.human_keypoints(_q(FF_MCP=theta), "right")
    expected = kp[_kp("ff_proximal")] + 0.044 * np.array([0.0, -np.sin(theta), np.cos(theta)])
    np.testing.assert_allclose(kp[_kp("ff_middle")], expected, atol=1e-12)
    # Wrist deviation rotates the hand about the y axis through (0, 0, 0.256): the tip moves towards +x.
    delta = 0.3
    rest = hh.human_keypoints(np.zeros(N_JOINTS), "right")[_kp("mf_tip")] - hh.WRIST_JOINT
    rot_y = np.array([[np.cos(delta), 0, np.sin(delta)], [0, 1, 0], [-np.sin(delta), 0, np.cos(delta)]])
    tip = hh.human_keypoints(_q(WRIST_DEV=delta), "right")[_kp("mf_tip")]
    np.testing.assert_allclose(tip, hh.WRIST_JOINT + rot_y @ rest, atol=1e-12)


@pytest.mark.parametrize("digit", hh.DIGITS)
def test_flexion_moves_tips_to_the_palm(digit):
    rest = hh.human_keypoints(np.zeros(N_JOINTS), "right")
    tip = _kp(f"{digit}_tip")
    flex_joints = [j for j in hh.HUMAN_JOINT_NAMES if j.startswith(digit.upper()) and "ABD" not in j]
    for joint in flex_joints + ["WRIST_FLEX"]:
        bent = hh.human_keypoints(_q(**{joint: 0.5}), "right")
        assert bent[tip, 1] < rest[tip, 1] - 1e-3, joint


def test_bone_lengths_equal_proportions():
    rng = np.random.default_rng(3)
    proportions = hh.HandProportions.sample(rng)
    kp = hh.human_keypoints(_random_q(rng, 8), "left", proportions)  # (8, 21, 3)
    digits = kp[:, 1:].reshape(8, 5, 4, 3)
    np.testing.assert_allclose(
        np.linalg.norm(np.diff(digits, axis=2), axis=-1),
        np.broadcast_to(proportions.bones, (8, 5, 3)),
        atol=1e-12,
    )
    knuckle_distance = np.linalg.norm(digits[:, :, 0] - kp[:, None, 0], axis=-1)  # (8, 5)
    np.testing.assert_allclose(
        knuckle_distance, np.broadcast_to(np.linalg.norm(proportions.knuckles, axis=1), (8, 5))
    )


def test_mirror_and_broadcasting():
    q = _random_q(np.random.default_rng(4), 6).reshape(2, 3, N_JOINTS)
    right, left = hh.human_keypoints(q, "right"), hh.human_keypoints(q, "left")
    assert right.shape == (2, 3, 21, 3)
    np.testing.assert_allclose(left, right * [-1.0, 1.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(right[1, 2], hh.human_keypoints(q[1, 2], "right"))


def test_proportions_differ_from_the_robot():
    human = hh.human_keypoints(np.zeros(N_JOINTS), "right")
    robot = hm.keypoints(np.zeros(len(hm.JOINT_NAMES)), "right")
    length = {name: np.linalg.norm(k[_kp("mf_tip")] - k[0]) for name, k in (("h", human), ("r", robot))}
    assert 1.05 < length["r"] / length["h"] < 1.15
    thumb = {
        name: np.linalg.norm(np.diff(k[1:5], axis=0), axis=1).sum()
        for name, k in (("h", human), ("r", robot))
    }
    finger = {
        name: np.linalg.norm(np.diff(k[9:13], axis=0), axis=1).sum()
        for name, k in (("h", human), ("r", robot))
    }
    assert thumb["h"] / finger["h"] > thumb["r"] / finger["r"] + 0.03


def test_sampled_proportions_vary_by_a_few_percent():
    default = np.array(hh.HandProportions.default().bones)
    a, b = (np.array(hh.HandProportions.sample(np.random.default_rng(s)).bones) for s in (0, 1))
    np.testing.assert_array_equal(a, np.array(hh.HandProportions.sample(np.random.default_rng(0)).bones))
    assert not np.allclose(a, b)
    assert np.all(np.abs(a / default - 1.0) < 0.25) and np.all(np.abs(b / default - 1.0) < 0.25)


def test_bone_capsules():
    kp = hh.human_keypoints(_random_q(np.random.default_rng(5), 4), "right")
    segments, radii = hh.bone_capsules(kp)
    assert segments.shape == (4, 24, 2, 3) and radii.shape == (24,)
    np.testing.assert_array_equal(segments[:, 0], kp[:, [_kp("th_proximal"), _kp("th_middle")]])
    np.testing.assert_array_equal(segments[:, 14], kp[:, [_kp("lf_distal"), _kp("lf_tip")]])
    finger_radii = radii[3:15]
    assert np.all((finger_radii >= 0.0065) & (finger_radii <= 0.0105)) and np.all(radii <= 0.015)


def test_tactile_sites_order_and_palmar_side():
    kp = hh.human_keypoints(np.zeros(N_JOINTS), "right")
    centres, radii = hh.tactile_sites(kp, "right")
    assert centres.shape == (len(hm.TACTILE_SENSORS), 3) and radii.shape == (20,)
    names = [name for name, _ in hm.TACTILE_SENSORS]
    for finger in ("ff", "mf", "rf", "lf"):
        knuckle = centres[names.index(f"{finger}knuckle")]
        np.testing.assert_allclose(knuckle[[0, 2]], kp[_kp(f"{finger}_proximal"), [0, 2]], atol=1e-3)
        for start, end, seg in (("proximal", "middle", "proximal"), ("middle", "distal", "middle"),
                                ("distal", "tip", "distal")):  # fmt: skip
            site = centres[names.index(f"{finger}{seg}")]
            a, b = kp[_kp(f"{finger}_{start}")], kp[_kp(f"{finger}_{end}")]
            assert a[2] < site[2] < b[2]  # along its own bone
            assert site[1] < a[1] and np.isclose(site[0], a[0])  # straight finger: pad straight to -y
    assert centres[names.index("palm"), 2] < centres[names.index("mfknuckle"), 2]


def test_tactile_pad_of_a_flexed_bone_by_hand():
    theta = 0.8
    kp = hh.human_keypoints(_q(MF_MCP=theta), "right")
    centres, radii = hh.tactile_sites(kp, "right")
    site = centres[[n for n, _ in hm.TACTILE_SENSORS].index("mfproximal")]
    axis_point = 0.5 * (kp[_kp("mf_proximal")] + kp[_kp("mf_middle")])
    pad_dir = np.array([0.0, -np.cos(theta), -np.sin(theta)])  # -y rotated with the bone about +x
    offset = site - axis_point
    np.testing.assert_allclose(offset / np.linalg.norm(offset), pad_dir, atol=1e-9)
    # The sphere reaches SENSOR_PROTRUSION beyond the skin capsule on the pad.
    skin_radius = hh.bone_capsules(kp)[1][3 * hh.DIGITS.index("mf")]
    assert np.isclose(np.linalg.norm(offset) + radii[12], skin_radius + hh.SENSOR_PROTRUSION)


def test_tactile_sites_curled_and_mirrored():
    q = _random_q(np.random.default_rng(6), 16)
    right, left = hh.human_keypoints(q, "right"), hh.human_keypoints(q, "left")
    c_right, _ = hh.tactile_sites(right, "right")
    c_left, _ = hh.tactile_sites(left, "left")
    np.testing.assert_allclose(c_left, c_right * [-1.0, 1.0, 1.0], atol=1e-12)
    curled = hh.human_keypoints(_q(RF_MCP=1.2, RF_PIP=1.3, RF_DIP=1.0), "left")
    centres, _ = hh.tactile_sites(curled, "left")
    names = [n for n, _ in hm.TACTILE_SENSORS]
    points = curled[[_kp(f"rf_{p}") for p in ("proximal", "middle", "distal", "tip")]]
    inside = points.mean(axis=0)  # the curl's inside
    for k, seg in enumerate(("proximal", "middle", "distal")):
        axis_point = points[k] + (0.6 if seg == "distal" else 0.5) * (points[k + 1] - points[k])
        offset = centres[names.index(f"rf{seg}")] - axis_point
        assert abs(offset @ (points[k + 1] - points[k])) < 1e-12
        assert offset @ (inside - axis_point) > 0, seg


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match=r"\(\.\.\., 22\)"):
        hh.human_keypoints(np.zeros(24), "right")
    with pytest.raises(ValueError, match=r"\(\.\.\., 21, 3\)"):
        hh.tactile_sites(np.zeros((20, 3)), "right")
    with pytest.raises(ValueError, match=r"\(\.\.\., 21, 3\)"):
        hh.bone_capsules(np.zeros((21, 2)))
    with pytest.raises(ValueError, match="side"):
        hh.human_keypoints(np.zeros(22), "middle")
