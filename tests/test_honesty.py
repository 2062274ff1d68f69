"""Physical-honesty bookkeeping: axial speeds from known rigid motions, explained rotation, trackers."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from vtao_lib.config import load_config
from vtao_lib.sim.honesty import (
    HonestyTracker,
    axial_speed,
    gate_failures,
    honest_success,
    honest_success_v1,
    rotation_explained,
    sticks,
)

ROOT = Path(__file__).resolve().parents[1]


def _rigid_disc(omega: float, axis: np.ndarray, centre: np.ndarray, n: int = 12, seed: int = 0):
    """Points of a body turning at omega about (centre, axis) and their velocities v = (omega axis) x r."""
    rng = np.random.default_rng(seed)
    points = centre + rng.uniform(-0.05, 0.05, size=(n, 3))  # [n, 3], some off the disc's plane
    velocities = np.cross(omega * axis, points - centre)  # [n, 3]
    return points, velocities


@pytest.mark.parametrize("omega", [2.5, -1.7, 0.0, 40.0])
def test_axial_speed_of_a_rigidly_turning_disc_is_its_angular_speed(omega):
    axis = np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0])
    centre = np.array([0.1, -0.2, 0.3])
    points, velocities = _rigid_disc(omega, axis, centre)
    np.testing.assert_allclose(axial_speed(points, velocities, centre, axis), omega, atol=1e-9)
    # Any other point on the axis describes the same axis.
    np.testing.assert_allclose(axial_speed(points, velocities, centre + 0.7 * axis, axis), omega, atol=1e-9)


def test_axial_speed_sign_follows_the_right_hand_rule():
    # A point at +x moving along +y turns counter-clockwise about +z: +v/r.
    z = np.array([0.0, 0.0, 1.0])
    speeds = axial_speed(
        np.array([[0.02, 0.0, 0.0], [0.0, 0.02, 0.5]]),
        np.array([[0.0, 0.1, 0.0], [0.1, 0.0, 0.0]]),  # the second: at +y moving +x, clockwise
        np.zeros(3),
        z,
    )
    np.testing.assert_allclose(speeds, [5.0, -5.0])
    # About -z the same motions turn the other way.
    np.testing.assert_allclose(
        axial_speed(np.array([[0.02, 0.0, 0.0]]), np.array([[0.0, 0.1, 0.0]]), np.zeros(3), -z), [-5.0]
    )


def test_axial_speed_ignores_radial_and_axial_motion_and_points_on_the_axis():
    z = np.array([0.0, 0.0, 1.0])
    points = np.array([[0.03, 0.0, 0.1], [0.03, 0.0, 0.1], [0.0, 0.0, 0.2], [0.0, 0.0, -0.1]])
    velocities = np.array(
        [
            [0.5, 0.0, 0.0],  # radial: no rotation
            [0.0, 0.0, 0.5],  # along the axis: no rotation
            [0.3, -0.2, 0.1],  # a point on the axis
            [0.0, 0.0, 0.0],
        ]
    )
    speeds = axial_speed(points, velocities, np.zeros(3), z)
    np.testing.assert_array_equal(np.isfinite(speeds), True)
    np.testing.assert_allclose(speeds, 0.0, atol=1e-12)


def test_rotation_explained_when_a_contact_keeps_up():
    tol = 1.0
    # Cap at 2 rad/s; one touching point at 1.5 rad/s lags by less than the tolerance.
    assert rotation_explained(0.01, 2.0, np.array([0.0, 1.5]), tol)
    # A finger faster than the cap (sliding over it) explains it.
    assert rotation_explained(0.01, 2.0, np.array([6.0]), tol)
    # Lagging by exactly the tolerance still counts.
    assert rotation_explained(0.01, 2.0, np.array([1.0]), tol)


def test_rotation_unexplained_when_the_cap_outruns_every_contact():
    tol = 1.0
    assert not rotation_explained(0.01, 2.0, np.array([0.5, 0.9, -3.0]), tol)
    assert not rotation_explained(0.01, 5.0, np.array([3.9]), tol)
    # A tighter tolerance rejects what a looser one accepts.
    assert rotation_explained(0.01, 2.0, np.array([1.5]), 1.0)
    assert not rotation_explained(0.01, 2.0, np.array([1.5]), 0.1)


def test_rotation_unexplained_without_contacts():
    assert not rotation_explained(0.01, 2.0, np.zeros(0), 1.0)
    assert not rotation_explained(-0.01, -2.0, np.zeros(0), 100.0)


def test_rotation_explained_for_negative_rotation():
    tol = 1.0
    # Cap turning at -2 rad/s: a point at -1.5 keeps up, one at -0.5 or +3 (wrong way) does not.
    assert rotation_explained(-0.01, -2.0, np.array([-1.5]), tol)
    assert rotation_explained(-0.01, -2.0, np.array([-6.0]), tol)
    assert not rotation_explained(-0.01, -2.0, np.array([-0.5]), tol)
    assert not rotation_explained(-0.01, -2.0, np.array([3.0]), tol)
    # The positive-direction test would accept -0.5 against -2: the sign matters.
    assert rotation_explained(0.01, -2.0, np.array([-0.5]), tol)


def test_rotation_explained_for_a_finger_moving_with_the_cap_surface():
    # The cap and a finger pad glued to its rim turn together about a tilted axis: explained; the same
    # cap with a still finger on it at 3 rad/s is not (tolerance 1 rad/s).
    axis = np.array([0.0, 0.3, 1.0]) / np.linalg.norm([0.0, 0.3, 1.0])
    centre = np.array([0.0, 0.0, 0.15])
    omega = 3.0
    pad = centre + np.cross(axis, [1.0, 0.0, 0.0]) * 0.018  # on the rim, perpendicular to the axis
    moving = np.cross(omega * axis, pad - centre)
    speed_with = axial_speed(pad[None], moving[None], centre, axis)
    speed_still = axial_speed(pad[None], np.zeros((1, 3)), centre, axis)
    assert rotation_explained(omega / 480, omega, speed_with, 1.0)
    assert not rotation_explained(omega / 480, omega, speed_still, 1.0)


def _substep(t, d_theta, explained, penetration, force, cap_speed, stuck=False, body_force=0.0, hinge=None,
             joint=0.0):  # fmt: skip
    """One substep into ``t``: a hand-cap force, the hinge speed the cap speed unless given."""
    hinge = cap_speed if hinge is None else hinge
    t.record(d_theta, explained, stuck, penetration, force, body_force, cap_speed, hinge, joint)


def test_tracker_sums_and_maxima():
    t = HonestyTracker()
    assert t.explained_fraction == 1.0 and t.stick_fraction == 1.0  # nothing turned
    _substep(t, 0.10, True, 0.001, 5.0, 3.0, stuck=True, joint=2.0)
    _substep(t, 0.05, False, 0.003, 2.0, -4.0, body_force=9.0, hinge=-3.5, joint=7.5)
    _substep(t, -0.02, True, 0.002, 7.0, 1.0)
    _substep(t, 0.0, True, 0.0, 0.0, 0.0)
    assert t.explained == pytest.approx(0.08)
    assert t.unexplained == pytest.approx(0.05)
    assert t.stuck == pytest.approx(0.10)
    assert t.max_penetration == pytest.approx(0.003)
    assert t.peak_cap_contact_force == pytest.approx(7.0)
    assert t.peak_body_contact_force == pytest.approx(9.0)
    assert t.peak_contact_force == pytest.approx(9.0)  # cap or body
    assert t.peak_cap_speed == pytest.approx(4.0)  # |-4|
    assert t.peak_hinge_speed == pytest.approx(3.5)
    assert t.peak_hand_joint_speed == pytest.approx(7.5)
    assert t.max_contact_force == 0.0  # only record_link_force sets it
    assert t.explained_fraction == pytest.approx(0.08 / 0.13)
    assert t.stick_fraction == pytest.approx(0.10 / 0.13)
    t.record_link_force(12.0)
    t.record_link_force(3.0)
    assert t.max_contact_force == pytest.approx(12.0)
    t.record_bottle(0.1, 0.02)
    t.record_bottle(0.05, 0.03)
    assert (t.max_bottle_tilt, t.max_bottle_shift) == (pytest.approx(0.1), pytest.approx(0.03))


def test_tracker_explained_fraction_of_unexplained_rotation():
    t = HonestyTracker()
    _substep(t, 0.3, False, 0.0, 0.0, 1.0)
    assert t.explained_fraction == pytest.approx(0.0)
    _substep(t, 0.9, True, 0.0, 0.0, 1.0)
    assert t.explained_fraction == pytest.approx(0.75)


def test_tracker_merge():
    episode = HonestyTracker(explained=1.0, unexplained=0.5, max_penetration=0.002, max_contact_force=4.0)
    episode.peak_cap_contact_force, episode.peak_cap_speed, episode.stuck = 30.0, 2.0, 0.5
    step = HonestyTracker()
    _substep(step, 0.2, True, 0.004, 10.0, 6.0, stuck=True)
    _substep(step, 0.1, False, 0.001, 50.0, 1.0, joint=9.0)
    step.record_link_force(3.0)
    step.record_bottle(0.2, 0.01)
    episode.merge(step)
    assert episode.explained == pytest.approx(1.2)
    assert episode.unexplained == pytest.approx(0.6)
    assert episode.stuck == pytest.approx(0.7)
    assert episode.max_penetration == pytest.approx(0.004)
    assert episode.max_contact_force == pytest.approx(4.0)  # the episode's was larger
    assert episode.peak_cap_contact_force == pytest.approx(50.0)
    assert episode.peak_cap_speed == pytest.approx(6.0)
    assert episode.peak_hand_joint_speed == pytest.approx(9.0)
    assert episode.max_bottle_tilt == pytest.approx(0.2)
    assert episode.explained_fraction == pytest.approx(1.2 / 1.8)
    # The step tracker is unchanged by the merge.
    assert step.explained == pytest.approx(0.2) and step.unexplained == pytest.approx(0.1)


def _tracker(explained, unexplained, penetration=0.0, force=0.0, **rest) -> HonestyTracker:
    """An episode's tracker; every rotation stuck unless ``stuck`` says otherwise."""
    fields = dict(
        explained=explained, unexplained=unexplained, stuck=explained + unexplained,
        max_penetration=penetration, max_contact_force=force,
    )  # fmt: skip
    return HonestyTracker(**(fields | rest))


LIMITS = dict(success_angle=4.0, min_explained_fraction=0.8, max_penetration=0.005, max_contact_force=20.0)
GATE = dataclasses.replace(
    load_config(ROOT / "config" / "default.yaml").env.honesty,
    success_angle=4.0, min_explained_fraction=0.8, max_penetration=0.005, max_contact_force=20.0,
    max_peak_joint_speed=10.0, min_stick_fraction=0.5, max_cap_contact_force=40.0,
    max_body_contact_force=30.0,
    max_hinge_speed=25.0, max_hand_hand_force=10.0, max_bottle_tilt=0.3, max_bottle_shift=0.03,
)  # fmt: skip


def test_honest_success_v1_boundaries():
    good = _tracker(4.0, 1.0, 0.001, 10.0)  # fraction exactly 0.8
    assert honest_success_v1(5.0, good, **LIMITS)
    assert not honest_success_v1(4.0, good, **LIMITS)  # "more than 4 rad"
    assert honest_success_v1(4.0 + 1e-9, good, **LIMITS)
    assert not honest_success_v1(5.0, _tracker(3.9, 1.1, 0.001, 10.0), **LIMITS)  # 0.78 explained
    assert not honest_success_v1(5.0, _tracker(4.0, 1.0, 0.005, 10.0), **LIMITS)  # 5 mm is too deep
    assert honest_success_v1(5.0, _tracker(4.0, 1.0, 0.0049, 10.0), **LIMITS)
    assert not honest_success_v1(5.0, _tracker(4.0, 1.0, 0.001, 20.0), **LIMITS)  # 20 N is too strong
    assert honest_success_v1(5.0, _tracker(4.0, 1.0, 0.001, 19.9), **LIMITS)
    assert not honest_success_v1(5.0, _tracker(0.0, 5.0), **LIMITS)  # a cap nothing turned
    assert not honest_success_v1(3.0, _tracker(3.0, 0.0), **LIMITS)


@pytest.mark.parametrize(
    ("field", "value", "check"),
    [
        ("max_penetration", 0.005, "penetration"),
        ("max_contact_force", 20.0, "mean_force"),
        ("peak_cap_contact_force", 40.0, "cap_contact_force"),
        ("peak_body_contact_force", 30.0, "body_contact_force"),
        ("peak_hinge_speed", 25.0, "hinge_speed"),
        ("peak_hand_joint_speed", 10.0, "joint_speed"),
        ("max_hand_contact_force", 10.0, "hand_hand_force"),
        ("max_bottle_tilt", 0.3, "bottle_tilt"),
        ("max_bottle_shift", 0.03, "bottle_shift"),
    ],
)
def test_gate_v2_fails_a_maximum_at_its_limit_and_passes_just_below(field, value, check):
    at, below = _tracker(4.0, 1.0, **{field: value}), _tracker(4.0, 1.0, **{field: 0.99 * value})
    assert gate_failures(at, GATE) == (check,)
    assert not honest_success(5.0, at, GATE)
    assert gate_failures(below, GATE) == () and honest_success(5.0, below, GATE)
    assert honest_success_v1(5.0, at, **LIMITS) == (check not in ("penetration", "mean_force"))  # v1 read 2


def test_gate_v2_shares_explained_and_stuck():
    assert gate_failures(_tracker(4.0, 1.0, stuck=2.5), GATE) == ()  # 0.8 explained, 0.5 stuck: the minima
    assert gate_failures(_tracker(4.0, 1.0, stuck=2.49), GATE) == ("stick",)
    assert gate_failures(_tracker(3.9, 1.1, stuck=1.0), GATE) == ("explained", "stick")
    assert gate_failures(_tracker(0.0, 0.0, stuck=0.0), GATE) == ()  # nothing turned: nothing to judge
    assert not honest_success(4.0, _tracker(4.0, 0.0), GATE)  # "more than 4 rad"


def test_a_contact_sticks_when_it_moves_with_the_cap():
    # the cap at 10 rad/s: a point at 6 or 14 rad/s about the axis is within 0.5 x 10 of it, 4.9 or 15.1 not
    assert sticks(10.0, [6.0], 0.5) and sticks(10.0, [14.0], 0.5)
    assert not sticks(10.0, [4.9], 0.5) and not sticks(10.0, [15.1], 0.5)
    assert sticks(10.0, [30.0, 10.5], 0.5)  # one of them
    assert sticks(-10.0, [-12.0], 0.5) and not sticks(-10.0, [12.0], 0.5)  # turning the other way
    assert not sticks(10.0, [], 0.5)


def test_hand_contact_force_is_the_largest_substep_sum_and_merges_as_a_maximum():
    step = HonestyTracker()
    for force in (0.0, 3.5, 1.25):
        step.record_hand_contact(force)
    assert step.max_hand_contact_force == pytest.approx(3.5)
    episode = HonestyTracker(max_hand_contact_force=2.0)
    episode.merge(step)
    assert episode.max_hand_contact_force == pytest.approx(3.5)
    episode.merge(HonestyTracker(max_hand_contact_force=1.0))
    assert episode.max_hand_contact_force == pytest.approx(3.5)
