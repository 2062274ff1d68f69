"""Pre-grasp poses: where each hand starts, solved per bottle from the hand's forward kinematics.

Right hand (fixed base, fingers down, palm toward the person): the first and middle fingertips rest
beside the cap on its far side (+x) at its mid-height, a few millimetres off its surface; the thumb is
aimed at the near side but, shorter than the fingers, ends above the cap (its height is weighted down in
the fit). Turning the cap is then a matter of pressing the fingertips and moving them sideways
(abduction, J3). The right *pinch* (``env.right_pregrasp: pinch``) opposes the thumb to them instead, as a
person holds a cap from above: the thumb tip on the cap's near side, the first and middle fingertips on its
far side, all three at its mid-height (the wrist flexed, the fingers' middle joints bent); its twist
(``sim/pinch_gait.py``) squeezes and turns the three contacts together about the cap's axis, a couple
without a net sideways push. Left hand (floating base, fingers forward, palm toward the bottle): its palm
faces the body 6 cm off its surface (the paper's stage-2 target offset), its thumb tucked across the
palm, out of the right fingers' way.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from vtao_lib.assets.bottles import Bottle
from vtao_lib.assets.hand_model import JOINT_LIMITS, JOINT_NAMES, KEYPOINT_NAMES, keypoints

# Right hand: forearm frame -> world. Fingers (+z local) point down (-z world); the palm (-y local)
# faces the person (-x world), so the head camera sees the palm side; the first finger is at +y.
RIGHT_HAND_ROTATION = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
# Left hand: fingers (+z local) point forward (+x world), the palm (-y local) faces the bottle (-y world),
# its thumb (-x local) is on top (+z world).
LEFT_HAND_ROTATION = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])

LEFT_MIN_GRASP_HEIGHT = 0.065  # m, keeps the left little finger off the table on short bottles
LEFT_GRASP_GAP = 0.06  # m, palm distance from the body surface in the pre-grasp (the stage-2 target offset)

FINGERTIP_CLEARANCE = 0.004  # m, gap between a pre-grasp fingertip's pad and the cap surface
FINGERTIP_RADIUS = 0.007  # m, distal capsule radius (hand_model)
PAD_SPREAD = 0.011  # m, first and middle fingertips sit this far either side of the cap's x axis

# Joint angles (rad) of the fingers that do not take part in the right pre-grasp, and the left hand.
RIGHT_REST = {"RFJ2": 1.3, "RFJ1": 1.3, "RFJ0": 1.3, "LFJ2": 1.3, "LFJ1": 1.3, "LFJ0": 1.3}
# The left thumb is tucked across the palm (THJ4, THJ3 1.0, THJ1 -0.5), below the top of every bottle's
# body: half-raised (THJ4, THJ3 0.6) it reached up to 4.4 cm above the shorter bodies, into the right
# fingers twisting the cap, and pressed on them with up to 37 N through the MuJoCo gait on bottles 0-5.
LEFT_PREGRASP = {
    "FFJ2": 0.2, "FFJ1": 0.2, "FFJ0": 0.2, "MFJ2": 0.2, "MFJ1": 0.2, "MFJ0": 0.2,
    "RFJ2": 0.2, "RFJ1": 0.2, "RFJ0": 0.2, "LFJ2": 0.2, "LFJ1": 0.2, "LFJ0": 0.2,
    "THJ4": 1.0, "THJ3": 1.0, "THJ1": -0.5,
}  # fmt: skip
# Joints the right pre-grasp solves for, and their starting guess.
RIGHT_SOLVED = {
    "FFJ3": 0.0, "FFJ2": 0.3, "FFJ1": 0.2, "MFJ3": 0.0, "MFJ2": 0.3, "MFJ1": 0.2,
    "THJ4": 0.9, "THJ3": 1.0, "THJ2": 0.0, "THJ1": 0.3, "THJ0": 0.3,
}  # fmt: skip
# Bounds on the first and middle fingers: nearly straight (a hooked finger would reach under the cap into
# the neck), yet off the hyperextension stop (a finger held at its joint limit cannot yield outward, and a
# sideways push then wedges it against the cap with forces no motor makes).
RIGHT_SOLVED_MAX = {"FFJ2": 0.6, "FFJ1": 0.45, "MFJ2": 0.6, "MFJ1": 0.45}
RIGHT_SOLVED_MIN = {"FFJ2": 0.25, "FFJ1": 0.2, "MFJ2": 0.25, "MFJ1": 0.2}

# The thumb is shorter than the fingers: its height may give way to straight fingers.
TIP_WEIGHTS = np.array([[1.0, 1.0, 0.15], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]])  # [3 tips, xyz]
_TIPS = [KEYPOINT_NAMES.index(n) for n in ("th_tip", "ff_tip", "mf_tip")]
_SOLVED = [JOINT_NAMES.index(n) for n in RIGHT_SOLVED]
_COUPLED_TO = {
    JOINT_NAMES.index(j1): JOINT_NAMES.index(j0) for j0, j1 in (("FFJ0", "FFJ1"), ("MFJ0", "MFJ1"))
}


def joint_vector(pose: dict[str, float]) -> np.ndarray:
    """[24] joint angles from a name -> angle mapping (others 0), clipped to the limits."""
    q = np.array([pose.get(name, 0.0) for name in JOINT_NAMES])
    return np.clip(q, JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])


def right_tip_targets(bottle: Bottle) -> np.ndarray:
    """[3, 3] world targets of the thumb, first and middle fingertip centres (bottle at the origin)."""
    r = bottle.cap_radius + FINGERTIP_RADIUS + FINGERTIP_CLEARANCE
    z = bottle.cap_joint_xyz[2] + 0.5 * bottle.cap_height
    x_far = np.sqrt(max(r**2 - PAD_SPREAD**2, 0.0))
    return np.array([[-r, 0.0, z], [x_far, PAD_SPREAD, z], [x_far, -PAD_SPREAD, z]])


def _full_q(solved: np.ndarray, joints: list[int] = _SOLVED) -> np.ndarray:
    """[24] the right rest pose with ``joints`` set to ``solved``, the coupled distal joints following."""
    q = joint_vector({**RIGHT_REST})
    q[joints] = solved
    return _with_coupled(q)


def _with_coupled(q: np.ndarray) -> np.ndarray:
    for j1, j0 in _COUPLED_TO.items():
        q[j0] = q[j1]
    return q


def _right_tips(q: np.ndarray, base: np.ndarray) -> np.ndarray:
    return base + keypoints(q, "right")[_TIPS] @ RIGHT_HAND_ROTATION.T  # [3, 3] world


def solve_right_pregrasp(bottle: Bottle) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles [24] and forearm world position [3] that put three fingertips around the cap."""
    targets = right_tip_targets(bottle)  # [3, 3]
    guess = np.array(list(RIGHT_SOLVED.values()))
    base0 = np.mean(targets - _right_tips(_full_q(guess), np.zeros(3)), axis=0)  # [3] forearm, tips centred
    upper = [min(JOINT_LIMITS[j, 1], RIGHT_SOLVED_MAX.get(JOINT_NAMES[j], np.inf)) for j in _SOLVED]
    lower = [max(JOINT_LIMITS[j, 0], RIGHT_SOLVED_MIN.get(JOINT_NAMES[j], -np.inf)) for j in _SOLVED]
    lo = np.concatenate([lower, base0 - 0.15])
    hi = np.concatenate([upper, base0 + 0.15])

    def residuals(x: np.ndarray) -> np.ndarray:
        tips = _right_tips(_full_q(x[: len(_SOLVED)]), x[len(_SOLVED) :])
        return np.concatenate([((tips - targets) * TIP_WEIGHTS).ravel(), 0.01 * (x[: len(_SOLVED)] - guess)])

    x0 = np.clip(np.concatenate([guess, base0]), lo + 1e-6, hi - 1e-6)
    sol = least_squares(residuals, x0, bounds=(lo, hi), xtol=1e-10, ftol=1e-10)
    return _full_q(sol.x[: len(_SOLVED)]), sol.x[len(_SOLVED) :]


# ----- the pinch ----------------------------------------------------------------------------------------
PINCH_SOLVED = (
    "WRJ1", "WRJ0", "FFJ3", "FFJ2", "FFJ1", "MFJ3", "MFJ2", "MFJ1", "THJ4", "THJ3", "THJ2", "THJ1", "THJ0",
)  # fmt: skip
PINCH_FINGERS = PINCH_SOLVED[2:]  # what the twist moves; the wrist and forearm stay where the pinch put them
PINCH_STARTS = 8  # random starting guesses of the pinch fit (seeded: the same pose every time)
_PINCH = [JOINT_NAMES.index(n) for n in PINCH_SOLVED]
_PINCH_FINGERS = [JOINT_NAMES.index(n) for n in PINCH_FINGERS]


def right_pinch_targets(bottle: Bottle, turn: float = 0.0, gap: float = FINGERTIP_CLEARANCE) -> np.ndarray:
    """[3, 3] world targets of the thumb, first and middle fingertip centres of the pinch (bottle at the
    origin): the thumb opposite the two fingers, at the cap's mid-height, ``gap`` off its surface (< 0:
    pressed into it), all three turned by ``turn`` rad about the cap's axis (counter-clockwise unscrews)."""
    rho = bottle.cap_radius + FINGERTIP_RADIUS + gap
    z = bottle.cap_joint_xyz[2] + 0.5 * bottle.cap_height
    spread = np.arcsin(min(PAD_SPREAD / rho, 0.9))
    angles = np.array([np.pi, spread, -spread]) + turn
    return np.stack([rho * np.cos(angles), rho * np.sin(angles), np.full(3, z)], axis=1)


def solve_right_pinch(bottle: Bottle) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles [24] and forearm world position [3] of the pinch (:func:`right_pinch_targets`): the
    best of ``PINCH_STARTS`` seeded fits of the wrist, finger and thumb joints and the forearm position."""
    targets = right_pinch_targets(bottle)  # [3, 3]
    _, reference = solve_right_pregrasp(bottle)  # the forearm starts from the fingertip pre-grasp's
    lo = np.concatenate([JOINT_LIMITS[_PINCH, 0], reference - 0.15])
    hi = np.concatenate([JOINT_LIMITS[_PINCH, 1], reference + 0.15])
    n = len(_PINCH)

    def residuals(x: np.ndarray) -> np.ndarray:
        return np.concatenate([(_right_tips(_full_q(x[:n], _PINCH), x[n:]) - targets).ravel(), 0.002 * x[:n]])

    best = None
    for start in range(PINCH_STARTS):
        guess = np.random.default_rng(start).uniform(JOINT_LIMITS[_PINCH, 0], JOINT_LIMITS[_PINCH, 1]) * 0.6
        x0 = np.clip(np.concatenate([guess, reference]), lo + 1e-6, hi - 1e-6)
        sol = least_squares(residuals, x0, bounds=(lo, hi))
        if best is None or sol.cost < best.cost:
            best = sol
    return _full_q(best.x[:n], _PINCH), best.x[n:]


def pinch_pose(home: np.ndarray, base: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """[24] the pinch ``home`` [24] (forearm at ``base``) with its finger and thumb joints refitted so that
    the three tips reach ``targets`` [3, 3] (the wrist kept)."""
    lo, hi = JOINT_LIMITS[_PINCH_FINGERS, 0], JOINT_LIMITS[_PINCH_FINGERS, 1]

    def residuals(x: np.ndarray) -> np.ndarray:
        q = home.copy()
        q[_PINCH_FINGERS] = x
        return np.concatenate(
            [(_right_tips(_with_coupled(q), base) - targets).ravel(), 0.002 * (x - home[_PINCH_FINGERS])]
        )

    sol = least_squares(residuals, np.clip(home[_PINCH_FINGERS], lo + 1e-6, hi - 1e-6), bounds=(lo, hi))
    q = home.copy()
    q[_PINCH_FINGERS] = sol.x
    return _with_coupled(q)


RIGHT_PREGRASPS = {"fingertips": solve_right_pregrasp, "pinch": solve_right_pinch}


_POSES: dict[tuple[str, str, str], tuple] = {}  # (bottle fingerprint, side, kind) -> the solved pose


def _solved_once(side: str, kind: str, bottle: Bottle, solve) -> tuple:
    """``solve()``'s pose, computed once per process for a bottle's shape: every scene of a process (both
    stages, the substeps-scaled envs, the renderer's copy) shares it. Read-only arrays."""
    key = (bottle.fingerprint, side, kind)
    if key not in _POSES:
        pose = tuple(None if x is None else np.array(x) for x in solve())
        for x in pose:
            if x is not None:
                x.flags.writeable = False
        _POSES[key] = pose
    return _POSES[key]


def right_pregrasp(bottle: Bottle, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """The right pre-grasp of ``kind`` (``env.right_pregrasp``): joint angles [24], forearm position [3]."""
    if kind not in RIGHT_PREGRASPS:
        raise ValueError(f"env.right_pregrasp: expected one of {sorted(RIGHT_PREGRASPS)}, got {kind!r}")
    return _solved_once("right", kind, bottle, lambda: RIGHT_PREGRASPS[kind](bottle))


def left_pregrasp(bottle: Bottle, kind: str) -> tuple[np.ndarray, np.ndarray | None]:
    """The left pre-grasp of ``kind`` (``env.left_pregrasp``): joint angles [24] and forearm position [3]
    (bottle at the origin), or None for ``palm``, which the scene anchors by its palm 6 cm off the body."""
    if kind == "palm":
        return joint_vector(LEFT_PREGRASP), None
    if kind == "wrap":
        from vtao_lib.sim.left_wrap import solve_left_wrap  # left_wrap builds on this module's constants

        return _solved_once("left", kind, bottle, lambda: solve_left_wrap(bottle))
    raise ValueError(f"env.left_pregrasp: expected one of ['palm', 'wrap'], got {kind!r}")


def left_root_position(bottle: Bottle, palm_local: np.ndarray) -> np.ndarray:
    """[3] where the left hand's root goes so that its palm centre (``palm_local`` [3], in the root frame with
    the base joints at 0) faces the body ``LEFT_GRASP_GAP`` away, at 40 % of the body height (at least
    ``LEFT_MIN_GRASP_HEIGHT``); the root turned by ``LEFT_HAND_ROTATION``."""
    height = max(0.4 * bottle.body_height, LEFT_MIN_GRASP_HEIGHT)
    target = np.array([-0.01, bottle.body_radius + LEFT_GRASP_GAP, height])
    return target - LEFT_HAND_ROTATION @ palm_local
