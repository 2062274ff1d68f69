"""Physical-honesty bookkeeping: axial speeds from known rigid motions, explained rotation, trackers."""

import numpy as np
import pytest

from vtao_lib.sim.honesty import HonestyTracker, axial_speed, honest_success, rotation_explained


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


def test_tracker_sums_and_maxima():
    t = HonestyTracker()
    assert t.explained_fraction == 1.0  # nothing turned
    t.record(0.10, True, 0.001, 5.0, 3.0)
    t.record(0.05, False, 0.003, 2.0, -4.0)
    t.record(-0.02, True, 0.002, 7.0, 1.0)
    t.record(0.0, True, 0.0, 0.0, 0.0)
    assert t.explained == pytest.approx(0.08)
    assert t.unexplained == pytest.approx(0.05)
    assert t.max_penetration == pytest.approx(0.003)
    assert t.peak_contact_force == pytest.approx(7.0)
    assert t.peak_cap_speed == pytest.approx(4.0)  # |-4|
    assert t.max_contact_force == 0.0  # only record_link_force sets it
    assert t.explained_fraction == pytest.approx(0.08 / 0.13)
    t.record_link_force(12.0)
    t.record_link_force(3.0)
    assert t.max_contact_force == pytest.approx(12.0)


def test_tracker_explained_fraction_of_unexplained_rotation():
    t = HonestyTracker()
    t.record(0.3, False, 0.0, 0.0, 1.0)
    assert t.explained_fraction == pytest.approx(0.0)
    t.record(0.9, True, 0.0, 0.0, 1.0)
    assert t.explained_fraction == pytest.approx(0.75)


def test_tracker_merge():
    episode = HonestyTracker(explained=1.0, unexplained=0.5, max_penetration=0.002, max_contact_force=4.0)
    episode.peak_contact_force, episode.peak_cap_speed = 30.0, 2.0
    step = HonestyTracker()
    step.record(0.2, True, 0.004, 10.0, 6.0)
    step.record(0.1, False, 0.001, 50.0, 1.0)
    step.record_link_force(3.0)
    episode.merge(step)
    assert episode.explained == pytest.approx(1.2)
    assert episode.unexplained == pytest.approx(0.6)
    assert episode.max_penetration == pytest.approx(0.004)
    assert episode.max_contact_force == pytest.approx(4.0)  # the episode's was larger
    assert episode.peak_contact_force == pytest.approx(50.0)
    assert episode.peak_cap_speed == pytest.approx(6.0)
    assert episode.explained_fraction == pytest.approx(1.2 / 1.8)
    # The step tracker is unchanged by the merge.
    assert step.explained == pytest.approx(0.2) and step.unexplained == pytest.approx(0.1)


def _tracker(explained, unexplained, penetration=0.0, force=0.0) -> HonestyTracker:
    return HonestyTracker(
        explained=explained, unexplained=unexplained, max_penetration=penetration, max_contact_force=force
    )


LIMITS = dict(success_angle=4.0, min_explained_fraction=0.8, max_penetration=0.005, max_contact_force=20.0)


def test_honest_success_boundaries():
    good = _tracker(4.0, 1.0, 0.001, 10.0)  # fraction exactly 0.8
    assert honest_success(5.0, good, **LIMITS)
    assert not honest_success(4.0, good, **LIMITS)  # "more than 4 rad"
    assert honest_success(4.0 + 1e-9, good, **LIMITS)
    assert not honest_success(5.0, _tracker(3.9, 1.1, 0.001, 10.0), **LIMITS)  # 0.78 explained
    assert not honest_success(5.0, _tracker(4.0, 1.0, 0.005, 10.0), **LIMITS)  # 5 mm is too deep
    assert honest_success(5.0, _tracker(4.0, 1.0, 0.0049, 10.0), **LIMITS)
    assert not honest_success(5.0, _tracker(4.0, 1.0, 0.001, 20.0), **LIMITS)  # 20 N is too strong
    assert honest_success(5.0, _tracker(4.0, 1.0, 0.001, 19.9), **LIMITS)
    assert not honest_success(5.0, _tracker(0.0, 5.0), **LIMITS)  # a cap nothing turned
    assert not honest_success(3.0, _tracker(3.0, 0.0), **LIMITS)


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
