"""The stage-specific rewards (paper, Method C) against numbers worked out by hand."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vtao_lib.config import RewardConfig
from vtao_lib.sim.rewards import (
    RewardInputs,
    axis_tilt,
    left_stage1_terms,
    left_stage2_terms,
    quaternion_angle,
    reward_terms,
    right_terms,
    rotation_vector,
)

# The paper's coefficients (Method C), written out here rather than read from a profile.
PAPER = RewardConfig(
    alpha1=-5.0,
    alpha2=0.05,
    alpha3=0.5,
    alpha4=1.1,
    alpha5=0.5,
    beta1=1.0,
    beta2=1.0,
    beta3=1.0,
    angle_cap=4.0,
    cap_speed_bound=3.0,
    left_target_offset_y=-0.06,
)
# Distinct coefficients: a term that reads the wrong weight gives a different number.
DISTINCT = RewardConfig(
    alpha1=-2.0,
    alpha2=0.3,
    alpha3=0.7,
    alpha4=1.3,
    alpha5=0.9,
    beta1=2.0,
    beta2=3.0,
    beta3=4.0,
    angle_cap=2.5,
    cap_speed_bound=5.0,
    left_target_offset_y=-0.06,
)


def test_left_stage1_distance_and_contact():
    terms = left_stage1_terms(0.1, 3, PAPER)
    assert terms["left_distance"] == pytest.approx(-0.5)  # -5 * 0.1
    assert terms["left_contact"] == pytest.approx(0.15)  # 0.05 * 3
    assert set(terms) == {"left_distance", "left_contact"}
    zero = left_stage1_terms(0.0, 0, PAPER)
    assert zero == {"left_distance": 0.0, "left_contact": 0.0}
    other = left_stage1_terms(0.25, 4, DISTINCT)
    assert other["left_distance"] == pytest.approx(-0.5)  # -2 * 0.25
    assert other["left_contact"] == pytest.approx(1.2)  # 0.3 * 4


@pytest.mark.parametrize(
    ("a_c", "expected"),
    [(5.0, 2.0), (4.0, 2.0), (1.0, 0.5), (0.0, 0.0), (-1.0, -0.5), (100.0, 2.0)],
)
def test_right_angle_term_is_capped_at_four_rad(a_c, expected):
    # 0.5 * min(a_c, 4.0)
    assert right_terms(a_c, 0.0, False, 1.0, PAPER)["right_angle"] == pytest.approx(expected)


def test_right_angle_term_uses_the_configured_cap():
    assert right_terms(3.0, 0.0, False, 1.0, DISTINCT)["right_angle"] == pytest.approx(0.7 * 2.5)
    assert right_terms(2.0, 0.0, False, 1.0, DISTINCT)["right_angle"] == pytest.approx(0.7 * 2.0)


@pytest.mark.parametrize(
    ("v_c", "c_flag", "expected"),
    [
        (7.0, True, 3.3),  # 1.1 * min(7, 3)
        (7.0, False, 0.0),  # no contact, no speed reward
        (2.0, True, 2.2),  # below the bound: 1.1 * 2
        (-7.0, True, -3.3),  # turning back is bounded too
        (-2.0, True, -2.2),
        (3.0, True, 3.3),
    ],
)
def test_right_speed_term_bounded_and_gated_by_contact(v_c, c_flag, expected):
    assert right_terms(0.0, v_c, c_flag, 1.0, PAPER)["right_speed"] == pytest.approx(expected)


def test_right_speed_term_uses_the_configured_bound():
    assert right_terms(0.0, 7.0, True, 1.0, DISTINCT)["right_speed"] == pytest.approx(1.3 * 5.0)


@pytest.mark.parametrize(
    ("d_fz", "expected"),
    [(0.02, 0.5 * math.exp(-0.2)), (0.0, 0.5), (0.1, 0.5 * math.exp(-1.0)), (0.5, 0.5 * math.exp(-5.0))],
)
def test_right_approach_term(d_fz, expected):
    # 0.5 * exp(-10 d_fz)
    assert right_terms(0.0, 0.0, False, d_fz, PAPER)["right_approach"] == pytest.approx(expected)


def test_right_terms_keys():
    assert set(right_terms(1.0, 1.0, True, 0.01, PAPER)) == {"right_angle", "right_speed", "right_approach"}


def test_left_stage2_terms():
    terms = left_stage2_terms(0.1, 0.05, 0.5, PAPER)
    assert terms["left_approach"] == pytest.approx(math.exp(-0.5))  # exp(-5 * 0.1)
    assert terms["bottle_stability"] == pytest.approx(math.exp(-0.5))  # exp(-10 * 0.05)
    assert terms["upright"] == pytest.approx(1.0 / 1.5)  # 1 / (|0.5| + 1)
    assert left_stage2_terms(0.1, 0.05, -0.5, PAPER)["upright"] == pytest.approx(1.0 / 1.5)
    at_rest = left_stage2_terms(0.0, 0.0, 0.0, PAPER)
    assert at_rest == pytest.approx({"left_approach": 1.0, "bottle_stability": 1.0, "upright": 1.0})
    other = left_stage2_terms(0.2, 0.1, 1.0, DISTINCT)
    assert other["left_approach"] == pytest.approx(2.0 * math.exp(-1.0))
    assert other["bottle_stability"] == pytest.approx(3.0 * math.exp(-1.0))
    assert other["upright"] == pytest.approx(4.0 / 2.0)


def _quat_x(angle: float) -> np.ndarray:
    """(x, y, z, w) of a rotation by angle about x, written out."""
    return np.array([math.sin(angle / 2), 0.0, 0.0, math.cos(angle / 2)])


def test_quaternion_angle_of_known_rotations():
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    assert quaternion_angle(_quat_x(math.pi / 6), identity) == pytest.approx(math.pi / 6)
    assert quaternion_angle(identity, _quat_x(math.pi / 6)) == pytest.approx(math.pi / 6)
    assert quaternion_angle(identity, identity) == pytest.approx(0.0, abs=1e-12)
    assert quaternion_angle(_quat_x(1.0), _quat_x(1.0)) == pytest.approx(0.0, abs=1e-7)
    # Two tilts about x: the difference is their difference.
    assert quaternion_angle(_quat_x(0.9), _quat_x(0.3)) == pytest.approx(0.6)
    # A 90-degree tilt about y.
    y90 = np.array([0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)])
    assert quaternion_angle(y90, identity) == pytest.approx(math.pi / 2)


def _quat_z(angle: float) -> np.ndarray:
    return np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)])


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of the rotation a after b, written out (Hamilton product a * b)."""
    (x1, y1, z1, w1), (x2, y2, z2, w2) = a, b
    return np.array(
        [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ]
    )


def test_axis_tilt_counts_tipping_and_not_the_spin_about_the_bottles_axis():
    """A bottle spun 1.2 rad about its upright axis has not tipped (quaternion_angle: 1.2); tipped 0.3 rad
    about x after that spin, it has tipped 0.3 rad; from a start already tipped 0.2 rad about x, a further
    0.5 rad about x is 0.5 rad, and a spin about the bottle's own (tipped) axis is none."""
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    spun = _quat_z(1.2)
    assert quaternion_angle(spun, identity) == pytest.approx(1.2)
    assert axis_tilt(spun, identity) == pytest.approx(0.0, abs=1e-7)
    assert axis_tilt(_compose(_quat_x(0.3), spun), identity) == pytest.approx(0.3)
    start = _quat_x(0.2)
    assert axis_tilt(_quat_x(0.7), start) == pytest.approx(0.5)
    assert axis_tilt(_compose(start, _quat_z(2.0)), start) == pytest.approx(0.0, abs=1e-7)  # own axis
    assert axis_tilt(2.0 * _quat_x(0.4), identity) == pytest.approx(0.4)  # not a unit quaternion


def test_quaternion_angle_is_the_relative_rotation_from_any_start():
    # q_bot = R_rel * q_ini with a 40-degree relative rotation about a tilted axis; q_ini arbitrary.
    q_ini = Rotation.from_euler("xyz", [30, -20, 70], degrees=True)
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    relative = Rotation.from_rotvec(math.radians(40) * axis)
    q_bot = relative * q_ini
    assert quaternion_angle(q_bot.as_quat(), q_ini.as_quat()) == pytest.approx(math.radians(40))
    # The sign of a quaternion does not change the orientation.
    assert quaternion_angle(-q_bot.as_quat(), q_ini.as_quat()) == pytest.approx(math.radians(40))


def _inputs(**kw) -> RewardInputs:
    base = dict(
        d_h2b=0.1, n_con=3, a_c=5.0, v_c=7.0, c_flag=True, d_fz=0.02, d_h2t=0.1, d_o2i=0.05, d_qua=0.5
    )
    base.update(kw)
    return RewardInputs(**base)


def test_reward_terms_stage1():
    terms = reward_terms(1, _inputs(), PAPER)
    assert set(terms) == {"left_distance", "left_contact", "right_angle", "right_speed", "right_approach"}
    expected = {
        "left_distance": -0.5,
        "left_contact": 0.15,
        "right_angle": 2.0,
        "right_speed": 3.3,
        "right_approach": 0.5 * math.exp(-0.2),
    }
    assert terms == pytest.approx(expected)
    assert sum(terms.values()) == pytest.approx(-0.5 + 0.15 + 2.0 + 3.3 + 0.5 * math.exp(-0.2))


def test_reward_terms_stage2():
    terms = reward_terms(2, _inputs(c_flag=False), PAPER)
    assert set(terms) == {
        "left_approach",
        "bottle_stability",
        "upright",
        "right_angle",
        "right_speed",
        "right_approach",
    }
    expected = {
        "left_approach": math.exp(-0.5),
        "bottle_stability": math.exp(-0.5),
        "upright": 1.0 / 1.5,
        "right_angle": 2.0,
        "right_speed": 0.0,
        "right_approach": 0.5 * math.exp(-0.2),
    }
    assert terms == pytest.approx(expected)


@pytest.mark.parametrize("stage", [0, 3, -1, "1"])
def test_reward_terms_rejects_bad_stage(stage):
    with pytest.raises(ValueError, match="stage"):
        reward_terms(stage, _inputs(), PAPER)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 0.3, 1.5, 3.0, np.pi - 1e-7, np.pi])
def test_rotation_vector_recovers_axis_and_angle(angle):
    """A rotation built from a known axis and angle (Rodrigues' formula, written out here) gives back that
    axis times that angle, the half-turn and the identity included, about axes along and off the frame's."""
    for axis in ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.3, -0.5, 0.81]):
        axis = np.array(axis) / np.linalg.norm(axis)
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rot = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        got = rotation_vector(rot)
        if angle > np.pi - 1e-6:  # a half-turn about -axis is the same rotation
            assert np.allclose(got, angle * axis, atol=1e-6) or np.allclose(got, -angle * axis, atol=1e-6)
        else:
            np.testing.assert_allclose(got, angle * axis, atol=1e-9)
