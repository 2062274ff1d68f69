"""The left wrap pre-grasp (``env.left_pregrasp: wrap``): the left hand around the bottle body, as a person
steadies a bottle whose cap the other hand twists.

The left hand keeps its orientation (fingers forward, +x; palm toward the bottle, -y; thumb on top): its
palm rests beside the body's +y side, the four fingers curl round its far side (``FINGER_ANGLES``), one
above the other, and the thumb reaches round its near side (``THUMB_ANGLES``), every pad a few millimetres
off the surface. The joints and the forearm position come from a seeded least-squares fit of the hand's
forward kinematics, with no link inside the body and the whole hand below the bottle's shoulder (the
right hand twists the cap above it). :func:`wrap_squeeze_pose` refits the finger and thumb joints with the
pads pressed into the body: the left hand's scripted hold.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from vtao_lib.assets.bottles import Bottle
from vtao_lib.assets.hand_model import (
    JOINT_LIMITS,
    JOINT_NAMES,
    KEYPOINT_NAMES,
    forward_kinematics,
    keypoints,
)
from vtao_lib.config import EnvConfig
from vtao_lib.sim.hand_geometry import PALM_CENTRE_LOCAL
from vtao_lib.sim.pregrasp import FINGERTIP_CLEARANCE, FINGERTIP_RADIUS, LEFT_HAND_ROTATION
from vtao_lib.sim.targets import ACTUATED, COUPLED

# Where round the body (0: +x, 90 degrees: the palm's side) the four fingertips and the thumb tip may end.
FINGER_ANGLES = np.deg2rad((-60.0, -15.0))
THUMB_ANGLES = np.deg2rad((165.0, 215.0))
PALM_GAP = 0.010  # m, palm surface to body surface
# Fingertip heights above the palm centre: the fingers' spacing on the Shadow Hand's palm (22 mm).
# The thumb, on top of this hand, reaches round the body from above the first finger.
TIP_HEIGHTS = {"th_tip": 0.04, "ff_tip": 0.033, "mf_tip": 0.011, "rf_tip": -0.011, "lf_tip": -0.033}
GRASP_HEIGHT = 0.4  # of the body height, the palm centre's height ...
MIN_GRASP_HEIGHT = 0.05  # m, ... at least: on short bottles, at 0.065 the wrap reached the right fingers
SHOULDER_CLEARANCE = 0.012  # m, every hand point stays this far below the top of the body ...
TABLE_CLEARANCE = 0.012  # m, ... and this far above the table
LINK_CLEARANCE = 0.012  # m, every finger point's axis this far outside the body (capsules: radius 7-13 mm)
HEIGHT_WEIGHT = 0.3  # fingertip heights matter less than their reach round the body
# The fit starts from this wrap (bottle 13's, thumb opposed) and from WRAP_STARTS seeded random guesses:
# random guesses alone end with the thumb on the fingers' side on 2 of the 15 bottles.
WRAP_GUESS = {
    "WRJ1": 0.14, "WRJ0": 0.49, "FFJ3": -0.17, "FFJ2": 0.54, "FFJ1": 1.09, "MFJ3": -0.06, "MFJ2": 0.66,
    "MFJ1": 1.08, "RFJ3": -0.09, "RFJ2": 0.66, "RFJ1": 1.05, "LFJ4": 0.0, "LFJ3": -0.08, "LFJ2": 0.62,
    "LFJ1": 1.02, "THJ4": -1.02, "THJ3": 1.22, "THJ2": 0.21, "THJ1": -0.52, "THJ0": -1.5,
}  # fmt: skip
WRAP_STARTS = 2
_FINGERS = [k for k in ACTUATED if not JOINT_NAMES[k].startswith("WR")]  # [18]: what the squeeze moves
_TIPS = [KEYPOINT_NAMES.index(name) for name in TIP_HEIGHTS]
_DIGIT_POINTS = [[KEYPOINT_NAMES.index(f"{d}_{p}") for p in ("proximal", "middle", "distal", "tip")] for d in
                 ("th", "ff", "mf", "rf", "lf")]  # fmt: skip


def body_radius_at(bottle: Bottle, z: float) -> float:
    """The body's collision radius at height ``z`` of the bottle frame (its widest radius for a mesh hull)."""
    for cylinder in bottle.body_collision or ():
        if cylinder.z_min <= z <= cylinder.z_max:
            return cylinder.radius
    return bottle.body_radius


def grasp_height(bottle: Bottle) -> float:
    """Height of the palm centre in the wrap (bottle frame)."""
    return max(GRASP_HEIGHT * bottle.body_height, MIN_GRASP_HEIGHT)


def _tip_residuals(bottle: Bottle, tips: np.ndarray, gap: float) -> np.ndarray:
    """[15] how far the thumb, first, middle, ring and little fingertips [5, 3] (bottle frame) are from
    ``gap`` off the body's surface (< 0: pressed into it), outside their angle range round it (as arc
    length) and, weighted down, from their height."""
    h = grasp_height(bottle)
    rho = np.array([body_radius_at(bottle, z) for z in tips[:, 2]]) + FINGERTIP_RADIUS + gap  # [5]
    angle = np.arctan2(tips[:, 1], tips[:, 0])  # [5] in (-pi, pi]
    angle[0] %= 2 * np.pi  # the thumb's range straddles pi
    lo, hi = np.array([THUMB_ANGLES] + [FINGER_ANGLES] * 4).T  # [5] each
    outside = np.maximum(lo - angle, 0.0) + np.maximum(angle - hi, 0.0)
    height = HEIGHT_WEIGHT * (tips[:, 2] - h - np.array(list(TIP_HEIGHTS.values())))
    return np.concatenate([np.hypot(tips[:, 0], tips[:, 1]) - rho, rho * outside, height])


def _coupled(q: np.ndarray) -> np.ndarray:
    """``q`` [24] with each coupled distal joint (J0) following its J1."""
    q[COUPLED[:, 0]] = q[COUPLED[:, 1]]
    return q


def _actuated_pose(x: np.ndarray) -> np.ndarray:
    """[24] the pose with the 20 actuated joints at ``x`` [20], the coupled ones following."""
    q = np.zeros(len(JOINT_NAMES))
    q[ACTUATED] = x
    return _coupled(q)


def _hand_points(q: np.ndarray, root: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World fingertips [5, 3], palm surface centre [3] and the finger axes' sample points [P, 3] (each
    keypoint from the proximal link on, and the midpoints between them) of the left hand at ``root``."""
    kp = keypoints(q, "left")  # [21, 3] forearm frame
    digits = kp[_DIGIT_POINTS]  # [5, 4, 3]
    samples = np.concatenate([digits[:, 1:], 0.5 * (digits[:, 1:] + digits[:, :-1])], axis=1).reshape(-1, 3)
    palm = forward_kinematics(q, "left")["palm"]
    palm_centre = palm[:3, :3] @ PALM_CENTRE_LOCAL + palm[:3, 3]
    to_world = lambda points: root + points @ LEFT_HAND_ROTATION.T  # noqa: E731
    return to_world(kp[_TIPS]), to_world(palm_centre), to_world(samples)


def _clearance_residuals(bottle: Bottle, points: np.ndarray) -> np.ndarray:
    """[3 P] how far each sample point lies inside the body (plus clearance), above its shoulder and below
    the table's clearance."""
    radius = np.array([body_radius_at(bottle, z) for z in points[:, 2]])
    inside = np.maximum(radius + LINK_CLEARANCE - np.hypot(points[:, 0], points[:, 1]), 0.0)
    above = np.maximum(points[:, 2] - (bottle.body_height - SHOULDER_CLEARANCE), 0.0)
    below = np.maximum(TABLE_CLEARANCE - points[:, 2], 0.0)
    return 3.0 * np.concatenate([np.where(points[:, 2] < bottle.body_height, inside, 0.0), above, below])


def solve_left_wrap(bottle: Bottle) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles [24] and forearm world position [3] (bottle at the origin) of the wrap: the best of the
    fits of the 20 actuated joints and the forearm position from ``WRAP_GUESS`` and the seeded guesses."""
    h = grasp_height(bottle)
    palm_target = np.array([0.0, body_radius_at(bottle, h) + PALM_GAP, h])
    n = len(ACTUATED)
    root0 = palm_target - LEFT_HAND_ROTATION @ np.array([0.0, -0.011, 0.325])  # the palm 0.325 m out
    lo = np.concatenate([JOINT_LIMITS[ACTUATED, 0], root0 - 0.2])
    hi = np.concatenate([JOINT_LIMITS[ACTUATED, 1], root0 + 0.2])

    def residuals(x: np.ndarray) -> np.ndarray:
        tips, palm, points = _hand_points(_actuated_pose(x[:n]), x[n:])
        return np.concatenate(
            [_tip_residuals(bottle, tips, FINGERTIP_CLEARANCE), palm - palm_target,
             _clearance_residuals(bottle, points),
             0.003 * x[:n]]
        )  # fmt: skip

    guesses = [np.array([WRAP_GUESS[JOINT_NAMES[k]] for k in ACTUATED])] + [
        np.random.default_rng(start).uniform(JOINT_LIMITS[ACTUATED, 0], JOINT_LIMITS[ACTUATED, 1]) * 0.6
        for start in range(WRAP_STARTS)
    ]
    best = None
    for guess in guesses:
        x0 = np.clip(np.concatenate([guess, root0]), lo + 1e-6, hi - 1e-6)
        sol = least_squares(residuals, x0, bounds=(lo, hi))
        if best is None or sol.cost < best.cost:
            best = sol
    return _actuated_pose(best.x[:n]), best.x[n:]


def wrap_squeeze_pose(home: np.ndarray, root: np.ndarray, bottle: Bottle, press: float) -> np.ndarray:
    """[24] the wrap ``home`` [24] (forearm at ``root`` [3]) with its finger and thumb joints refitted so that
    the five tips reach ``press`` m inside the body's surface (the wrist kept): the hold's joint targets."""
    lo, hi = JOINT_LIMITS[_FINGERS, 0], JOINT_LIMITS[_FINGERS, 1]

    def pose(x: np.ndarray) -> np.ndarray:
        q = home.copy()
        q[_FINGERS] = x
        return _coupled(q)

    def residuals(x: np.ndarray) -> np.ndarray:
        tips, _, _ = _hand_points(pose(x), root)
        return np.concatenate([_tip_residuals(bottle, tips, -press), 0.002 * (x - home[_FINGERS])])

    sol = least_squares(residuals, np.clip(home[_FINGERS], lo + 1e-6, hi - 1e-6), bounds=(lo, hi))
    return pose(sol.x)


# m, how far inside the body's surface the hold aims the five tips, per backend (README "The left wrap"):
# deeper squeezes passed the gate's 20 N with the grip alone, PyBullet's compliant contacts sooner.
HOLD_PRESS = {"mujoco": 0.004, "pybullet": 0.002}


def hold_actions(
    env_cfg: EnvConfig,
    bottle: Bottle,
    home: np.ndarray,
    root: np.ndarray,
    steps: int,
    press: float | None = None,
) -> np.ndarray:
    """[steps, 26] the left hand's part of the actions (20 joints, 6 base DoF) of the scripted hold: every
    step aims the finger and thumb targets at :func:`wrap_squeeze_pose` (the motors' force limits set the
    grip; ``press`` default: the backend's ``HOLD_PRESS``), the base stays where the wrap put it."""
    q = wrap_squeeze_pose(home, root, bottle, HOLD_PRESS[env_cfg.backend] if press is None else press)
    joints = np.clip((q[ACTUATED] - home[ACTUATED]) / env_cfg.physics.finger_action_window, -1.0, 1.0)
    return np.tile(np.concatenate([joints, np.zeros(6)]), (steps, 1))
