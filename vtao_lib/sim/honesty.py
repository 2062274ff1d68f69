"""Is the cap's rotation explained by the hands? Physical-honesty bookkeeping of the bottle-cap task.

PyBullet can spin the cap without a hand doing it (penetration recovery, friction that pushes the cap
faster than the finger moves). Every physics substep the env asks: did a hand point touching the cap move
with the cap's surface? A substep's rotation d_theta is *explained* when some touching hand point turns
about the cap axis at least as fast as the cap, within ``slip_tolerance`` (rad/s): a finger may slide over
a slower cap (kinetic friction drags it), but a cap that outruns every touching point is driven by
something else. Rotation with no hand on the cap is unexplained, and so is rotation whose only touching
hand has a joint moving faster than ``max_hand_joint_speed`` (twice the motors' speed limit): that hand
was kicked by the contact solver, its motion is an artefact too.

Contact force is the normal force on one hand link from the bottle, summed over its contact points and
averaged over a control step (1/30 s): what a fingertip force sensor reports. The solver's single-substep
impulse peaks (a link arriving at the cap at 0.3 m/s gives some 100 N for 2 ms) are kept separately as
``peak_contact_force`` and not judged; a finger that keeps crushing the cap is caught by the mean.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vtao_lib.config import HonestyConfig, TrainingSignalConfig


def axial_speed(
    points: np.ndarray, velocities: np.ndarray, axis_point: np.ndarray, axis: np.ndarray
) -> np.ndarray:
    """Angular speed about an axis of points moving with given velocities.

    points, velocities: [N, 3] world positions (m) and velocities (m/s); axis_point: [3]; axis: [3] unit.
    Returns [N] rad/s, positive counter-clockwise about ``axis``. A point on the axis gives 0. A loop over
    the points: a substep has 1 to 4 touching points, where numpy's per-call overhead is most of the cost.
    """
    axis, origin = tuple(np.asarray(axis).tolist()), tuple(np.asarray(axis_point).tolist())
    rows = zip(np.asarray(points).tolist(), np.asarray(velocities).tolist(), strict=True)
    return np.array([point_axial_speed(point, velocity, origin, axis) for point, velocity in rows])


def point_axial_speed(point, velocity, axis_point, axis) -> float:
    """Angular speed (rad/s) about ``axis`` (unit, through ``axis_point``) of one point moving at
    ``velocity``; 3 floats each, world frame. 0 on the axis."""
    (ax, ay, az), (ox, oy, oz) = axis, axis_point
    (px, py, pz), (vx, vy, vz) = point, velocity
    rx, ry, rz = px - ox, py - oy, pz - oz
    along = rx * ax + ry * ay + rz * az
    rx, ry, rz = rx - along * ax, ry - along * ay, rz - along * az  # perpendicular to the axis
    r2 = rx * rx + ry * ry + rz * rz
    # axis . (r x v): v . (axis x r), the speed of the point around the axis times |r|
    turning = ax * (ry * vz - rz * vy) + ay * (rz * vx - rx * vz) + az * (rx * vy - ry * vx)
    return 0.0 if r2 <= 1e-10 else turning / r2


def rotation_explained(d_theta: float, cap_speed: float, contact_speeds, tolerance: float) -> bool:
    """True when a touching hand point keeps up with the cap in the direction it turned.

    d_theta: rad the cap turned this substep; cap_speed: its angular speed about its axis (rad/s);
    contact_speeds: [N] angular speeds of the touching hand points about the same axis (rad/s; an array or
    a list of floats).
    """
    if d_theta >= 0.0:
        return any(speed >= cap_speed - tolerance for speed in contact_speeds)
    return any(speed <= cap_speed + tolerance for speed in contact_speeds)


@dataclass
class HonestyTracker:
    """Per-episode sums and maxima: explained and unexplained rotation, penetration, force, cap speed."""

    explained: float = 0.0  # rad of cap rotation explained by a touching hand point
    unexplained: float = 0.0  # rad of cap rotation nothing on the hands explains
    max_penetration: float = 0.0  # m, deepest hand-object penetration
    max_contact_force: float = 0.0  # N, largest control-step mean normal force on one hand link
    peak_contact_force: float = 0.0  # N, largest single-substep normal force at one contact point
    peak_cap_speed: float = 0.0  # rad/s, largest |cap speed| at a substep
    max_hand_contact_force: float = 0.0  # N, largest summed normal force between the two hands at a substep

    def record(
        self, d_theta: float, explained: bool, penetration: float, peak_force: float, cap_speed: float
    ) -> None:
        """Add one physics substep."""
        if explained:
            self.explained += d_theta
        else:
            self.unexplained += d_theta
        self.max_penetration = max(self.max_penetration, penetration)
        self.peak_contact_force = max(self.peak_contact_force, peak_force)
        self.peak_cap_speed = max(self.peak_cap_speed, abs(cap_speed))

    def record_hand_contact(self, force: float) -> None:
        """Add one substep's summed normal force (N) between the two hands (a contact no twist needs)."""
        self.max_hand_contact_force = max(self.max_hand_contact_force, force)

    def record_link_force(self, mean_force: float) -> None:
        """Add one control step's largest mean normal force on a hand link."""
        self.max_contact_force = max(self.max_contact_force, mean_force)

    def merge(self, step: HonestyTracker) -> None:
        """Fold one control step's tracker into an episode's."""
        self.explained += step.explained
        self.unexplained += step.unexplained
        self.max_penetration = max(self.max_penetration, step.max_penetration)
        self.max_contact_force = max(self.max_contact_force, step.max_contact_force)
        self.peak_contact_force = max(self.peak_contact_force, step.peak_contact_force)
        self.peak_cap_speed = max(self.peak_cap_speed, step.peak_cap_speed)
        self.max_hand_contact_force = max(self.max_hand_contact_force, step.max_hand_contact_force)

    @property
    def explained_fraction(self) -> float:
        """Explained share of the net rotation (1 when the cap did not turn)."""
        total = self.explained + self.unexplained
        return 1.0 if abs(total) < 1e-9 else self.explained / total


def guard_penalty(step: HonestyTracker, limits: HonestyConfig, signal: TrainingSignalConfig) -> float:
    """A training penalty just inside the honesty limits, >= 0: ``guard_weight`` per margin width by which
    the step's link force or penetration passes ``guard_margin`` of its limit (it keeps growing beyond the
    limit), so that the learner feels a limit before it breaks it."""
    total = 0.0
    for value, limit in (
        (step.max_contact_force, limits.max_contact_force),
        (step.max_penetration, limits.max_penetration),
    ):
        start = signal.guard_margin * limit
        total += max(value - start, 0.0) / (limit - start)
    return signal.guard_weight * total


def honest_success(
    cap_angle: float,
    tracker: HonestyTracker,
    success_angle: float,
    min_explained_fraction: float,
    max_penetration: float,
    max_contact_force: float,
) -> bool:
    """Success (cap beyond ``success_angle``) that the hands explain, without penetration or crushing."""
    return (
        cap_angle > success_angle
        and tracker.explained_fraction >= min_explained_fraction
        and tracker.max_penetration < max_penetration
        and tracker.max_contact_force < max_contact_force
    )


def breaks_honesty(step: HonestyTracker, limits: HonestyConfig, signal: TrainingSignalConfig) -> bool:
    """Whether one control step breaks the honesty limits: penetration or mean link force at or beyond the
    gate's limits, or more than ``break_unexplained_share`` of a rotation above ``break_min_rotation`` (rad)
    unexplained. Honesty-aware training ends the episode there, so that no reward follows an artefact."""
    explained, unexplained = abs(step.explained), abs(step.unexplained)
    return (
        step.max_penetration >= limits.max_penetration
        or step.max_contact_force >= limits.max_contact_force
        or (
            unexplained > signal.break_min_rotation
            and unexplained > signal.break_unexplained_share * (explained + unexplained)
        )
    )
