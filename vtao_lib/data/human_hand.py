"""A human hand: joint set, adult proportions, vectorised forward kinematics, skin capsules, glove sites.

Frames follow the robot hand (``vtao_lib.assets.hand_model``): the forearm frame, fingers along +z at
q = 0, the palm facing -y (flexion bends the fingers towards -y), the right thumb on +x, the left hand the
mirror image x -> -x (same q, keypoints with x negated). The first wrist joint (deviation, about +y,
positive towards the thumb side of the right hand) sits at the robot's WRJ1, (0, 0, 0.256); the second
(flexion, about +x, positive towards the palm) is ``wrist_axis_offset`` further along +z. Keypoint 0 is
on that second axis, like the robot's palm origin, and the palm frame is the wrist's frame there.

Every digit is the same chain, in ``KEYPOINT_NAMES`` order (thumb, ff, mf, rf, lf): a fixed base rotation
(identity for the fingers; for the thumb ``THUMB_SPREAD`` about +y, ``THUMB_TILT`` about +x, then
``THUMB_PRONATION`` about -z, so that the thumb points between the fingers and the radial side, a little
in front of the palm, its pad turned towards the fingers), an abduction about the base's +y (fingers:
positive towards +x, as the robot's J3; thumb: palmar abduction), then three flexions about the current
+x, each followed by a bone along the current +z. Keypoints: proximal = finger MCP / thumb CMC (the
knuckle), middle = PIP / thumb MCP, distal = DIP / thumb IP, tip = fingertip (end of the soft pad).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from vtao_lib.assets.hand_model import KEYPOINT_NAMES, MIRROR

DIGITS = ("th", "ff", "mf", "rf", "lf")
_DIGIT_JOINTS = {
    "th": ("TH_CMC_ABD", "TH_CMC_FLEX", "TH_MCP", "TH_IP"),
    **{
        d: (f"{d.upper()}_MCP_ABD", f"{d.upper()}_MCP", f"{d.upper()}_PIP", f"{d.upper()}_DIP")
        for d in DIGITS[1:]
    },
}
HUMAN_JOINT_NAMES = ("WRIST_DEV", "WRIST_FLEX") + tuple(j for d in DIGITS for j in _DIGIT_JOINTS[d])
_FINGER_LIMITS = ((-0.35, 0.35), (-0.35, 1.57), (0.0, 1.75), (-0.1, 1.4))  # abduction, MCP, PIP, DIP
_THUMB_LIMITS = ((-0.2, 1.0), (-0.3, 0.9), (-0.2, 1.0), (-0.3, 1.4))  # CMC abd, CMC flex, MCP, IP
HUMAN_JOINT_LIMITS = np.array([(-0.52, 0.35), (-1.05, 1.2), *_THUMB_LIMITS, *(_FINGER_LIMITS * 4)])  # (22, 2)
HUMAN_JOINT_LIMITS.flags.writeable = False

WRIST_JOINT = np.array([0.0, 0.0, 0.256])  # (3,) first wrist axis in the forearm frame (robot WRJ1)
THUMB_SPREAD, THUMB_TILT, THUMB_PRONATION = 0.75, 0.25, 0.9  # rad, fixed thumb base rotation
SENSOR_PROTRUSION = 0.002  # m, a glove sensor sphere reaches this far out of the skin

# Skin capsule radii (m): per digit the proximal, middle, distal bone (thumb: metacarpal, proximal, distal).
_DIGIT_RADII = np.array(
    [
        [0.012, 0.0105, 0.0095],
        [0.0095, 0.0085, 0.0078],
        [0.0098, 0.0088, 0.008],
        [0.0092, 0.0082, 0.0075],
        [0.0082, 0.0074, 0.0068],
    ]
)  # (5, 3) fmt: skip
_PALM_RADIUS_TO_MCP, _PALM_RADIUS_ACROSS, _THENAR_RADIUS = 0.012, 0.010, 0.014


@dataclass(frozen=True)
class HandProportions:
    """Bone lengths and knuckle positions of one person (m).

    ``knuckles``: thumb CMC then ff, mf, rf, lf MCP in the palm frame (origin keypoint 0, q = 0 axes);
    the finger MCPs lie in the palm plane y = 0 (``palm_normal`` is taken from them).
    ``bones``: per digit the proximal, middle and distal (to the fingertip) bone; for the thumb the
    metacarpal, proximal and distal phalanx.
    """

    wrist_axis_offset: float
    knuckles: tuple[tuple[float, float, float], ...]  # (5, 3)
    bones: tuple[tuple[float, float, float], ...]  # (5, 3)

    @classmethod
    def default(cls) -> HandProportions:
        """An adult hand: 9 cm palm to the middle MCP, 18.8 cm from keypoint 0 to the middle fingertip."""
        return cls(
            wrist_axis_offset=0.010,
            knuckles=((0.022, -0.010, 0.020), (0.025, 0.0, 0.087), (0.005, 0.0, 0.090),
                      (-0.013, 0.0, 0.085), (-0.029, 0.0, 0.076)),
            bones=((0.047, 0.033, 0.028), (0.044, 0.026, 0.022), (0.046, 0.028, 0.024),
                   (0.044, 0.027, 0.023), (0.035, 0.020, 0.021)),
        )  # fmt: skip

    @classmethod
    def sample(
        cls, rng: np.random.Generator, size_spread: float = 0.05, bone_spread: float = 0.03
    ) -> HandProportions:
        """The default scaled by a per-person size factor, each length and knuckle by its own few %."""
        base = cls.default()
        size = 1.0 + np.clip(rng.normal(0.0, size_spread), -2 * size_spread, 2 * size_spread)
        knuckles = np.array(base.knuckles) * size * (1.0 + rng.normal(0.0, bone_spread, (5, 1)))  # (5, 3)
        bones = np.array(base.bones) * size * (1.0 + rng.normal(0.0, bone_spread, (5, 3)))  # (5, 3)
        return replace(
            base,
            wrist_axis_offset=base.wrist_axis_offset * size,
            knuckles=tuple(map(tuple, knuckles.tolist())),
            bones=tuple(map(tuple, bones.tolist())),
        )


def _rotation(axis: int, angle: np.ndarray) -> np.ndarray:
    """(...,) angles -> (..., 3, 3) rotations about the coordinate axis 0 (x), 1 (y) or 2 (z)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    rot = np.zeros(np.shape(angle) + (3, 3))
    rot[..., axis, axis] = 1.0
    rot[..., i, i], rot[..., j, j] = c, c
    rot[..., i, j], rot[..., j, i] = -s, s
    return rot


_THUMB_BASE = _rotation(1, THUMB_SPREAD) @ _rotation(0, THUMB_TILT) @ _rotation(2, -THUMB_PRONATION)
_DIGIT_BASE = np.stack([_THUMB_BASE] + [np.eye(3)] * 4)  # (5, 3, 3)


def _side_sign(side: str) -> float:
    if side not in ("right", "left"):
        raise ValueError(f"side must be 'right' or 'left', got {side!r}")
    return 1.0 if side == "right" else -1.0


def human_keypoints(q_h, side: str, proportions: HandProportions | None = None) -> np.ndarray:
    """(..., 22) joint angles in HUMAN_JOINT_NAMES order -> (..., 21, 3) keypoints in KEYPOINT_NAMES order."""
    q = np.asarray(q_h, dtype=float)  # (..., 22)
    if q.shape[-1:] != (len(HUMAN_JOINT_NAMES),):
        raise ValueError(f"q_h must have shape (..., {len(HUMAN_JOINT_NAMES)}), got {q.shape}")
    sign = _side_sign(side)
    p = proportions or HandProportions.default()
    deviation = _rotation(1, q[..., 0])  # (..., 3, 3)
    palm = deviation @ _rotation(0, q[..., 1])  # (..., 3, 3)
    wrist = WRIST_JOINT + deviation[..., :, 2] * p.wrist_axis_offset  # (..., 3)
    digit_q = q[..., 2:].reshape(q.shape[:-1] + (5, 4))  # (..., 5, 4)
    frame = palm[..., None, :, :] @ _DIGIT_BASE @ _rotation(1, digit_q[..., 0])  # (..., 5, 3, 3)
    point = wrist[..., None, :] + np.einsum("...ij,dj->...di", palm, np.array(p.knuckles))  # (..., 5, 3)
    points = [point]
    bones = np.array(p.bones)  # (5, 3)
    for k in range(3):
        frame = frame @ _rotation(0, digit_q[..., k + 1])
        point = point + frame[..., :, 2] * bones[:, k, None]
        points.append(point)
    digits = np.stack(points, axis=-2).reshape(q.shape[:-1] + (20, 3))  # (..., 20, 3)
    out = np.concatenate([wrist[..., None, :], digits], axis=-2)  # (..., 21, 3)
    return out if sign > 0 else out @ MIRROR


def _check_keypoints(keypoints) -> np.ndarray:
    kp = np.asarray(keypoints, dtype=float)
    if kp.shape[-2:] != (len(KEYPOINT_NAMES), 3):
        raise ValueError(f"keypoints must have shape (..., {len(KEYPOINT_NAMES)}, 3), got {kp.shape}")
    return kp


def _digit_points(kp: np.ndarray) -> np.ndarray:
    """(..., 21, 3) -> (..., 5, 4, 3): per digit proximal, middle, distal, tip."""
    return kp[..., 1:, :].reshape(kp.shape[:-2] + (5, 4, 3))


_MCP = (5, 9, 13, 17)  # ff, mf, rf, lf proximal keypoints
_BONES = [(1 + 4 * d + k, 2 + 4 * d + k) for d in range(5) for k in range(3)]
_PALM = [(0, m) for m in _MCP] + [(0, 1), (1, 5)] + list(zip(_MCP[:-1], _MCP[1:], strict=True))
CAPSULE_SEGMENTS = np.array(_BONES + _PALM)  # (24, 2) keypoint indices: 15 bones, then 9 palm capsules
CAPSULE_RADII = np.concatenate(
    [_DIGIT_RADII.ravel(), [_PALM_RADIUS_TO_MCP] * 4, [_THENAR_RADIUS] * 2, [_PALM_RADIUS_ACROSS] * 3]
)  # (24,)


def bone_capsules(keypoints) -> tuple[np.ndarray, np.ndarray]:
    """Skin capsules: (..., 21, 3) keypoints -> segments (..., 24, 2, 3) and radii (24,) in m.

    The 15 digit bones (consecutive keypoints), then the palm: keypoint 0 to each finger MCP, keypoint 0
    to the thumb CMC and the CMC to the index MCP (thenar), and MCP to neighbouring MCP.
    """
    kp = _check_keypoints(keypoints)
    return kp[..., CAPSULE_SEGMENTS, :], CAPSULE_RADII.copy()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def palm_normal(keypoints, side: str) -> np.ndarray:
    """(..., 21, 3) -> (..., 3) unit normal out of the palm (-y at q = 0), from keypoint 0, ff and lf MCP."""
    kp = _check_keypoints(keypoints)
    to_ff, to_lf = kp[..., 5, :] - kp[..., 0, :], kp[..., 17, :] - kp[..., 0, :]
    return _side_sign(side) * _unit(np.cross(to_ff, to_lf))


_THUMB_PAD_REST = -_THUMB_BASE[:, 1]  # (3,) thumb pad normal at q = 0 in the palm frame (x, y, z)
TACTILE_RADII = np.array([0.016] + [0.008] * 4 + [0.008, 0.007, 0.007] + [0.006] * 12)  # (20,) m
_SEGMENT_FRACTION = np.array([0.5, 0.5, 0.6])  # where along a bone its pad sits (distal: the fingertip pad)


def tactile_sites(keypoints, side: str) -> tuple[np.ndarray, np.ndarray]:
    """Glove sensor spheres: (..., 21, 3) keypoints -> centres (..., 20, 3) and radii (20,) in m.

    Order of ``hand_model.TACTILE_SENSORS``: palm, the four MCP pads (ff, mf, rf, lf), then thumb, ff,
    mf, rf, lf proximal, middle, distal segment pads. A sphere of radius r sits on the palmar side of the
    skin capsule (radius R) it belongs to, its centre R + SENSOR_PROTRUSION - r from the axis point along
    the palmar direction: it reaches SENSOR_PROTRUSION out of the pad and lies inside the skin elsewhere,
    so that ``r - distance(centre, object)`` is the press depth of an object on the pad.

    Palmar directions: the palm normal n (from keypoint 0 and the ff and lf MCP) for the palm (at 0.4
    keypoint 0 + 0.6 mean MCP, thickness the palm capsule radius) and the MCP pads; for a digit segment
    with unit direction d_k, ``unit(e x d_k)`` with the digit's flexion axis
    ``e = d_1 x ref + d_1 x d_2 + d_2 x d_3`` (ref = n for the fingers, the thumb pad normal at rest in
    the palm frame for the thumb), exact for a straight digit and for any abduction, and set by the bends
    when the digit is curled. Segment pads sit half way along the bone, the distal one at 60 %.
    """
    kp = _check_keypoints(keypoints)  # (..., 21, 3)
    sign = _side_sign(side)
    normal = palm_normal(kp, side)  # (..., 3)
    to_mf = kp[..., 9, :] - kp[..., 0, :]  # (..., 3)
    along = _unit(to_mf - np.sum(to_mf * normal, axis=-1, keepdims=True) * normal)  # palm frame +z
    across = sign * np.cross(along, normal)  # (..., 3) palm frame +x, mirrored on the left (thumb side)
    palm_axes = np.stack([across, -normal, along], axis=-1)  # (..., 3, 3) columns: the palm frame axes
    thumb_ref = palm_axes @ _THUMB_PAD_REST  # (..., 3)
    ref = np.concatenate([thumb_ref[..., None, :], np.repeat(normal[..., None, :], 4, axis=-2)], axis=-2)

    points = _digit_points(kp)  # (..., 5, 4, 3)
    bones = points[..., 1:, :] - points[..., :-1, :]  # (..., 5, 3, 3)
    d = _unit(bones)
    flex_axis = (
        np.cross(d[..., 0, :], ref)
        + np.cross(d[..., 0, :], d[..., 1, :])
        + np.cross(d[..., 1, :], d[..., 2, :])
    )
    pad_dir = _unit(np.cross(flex_axis[..., None, :], d))  # (..., 5, 3, 3)
    on_axis = points[..., :-1, :] + _SEGMENT_FRACTION[:, None] * bones  # (..., 5, 3, 3)
    lift = (_DIGIT_RADII + SENSOR_PROTRUSION - TACTILE_RADII[5:].reshape(5, 3))[..., None]  # (5, 3, 1)
    segments = (on_axis + lift * pad_dir).reshape(kp.shape[:-2] + (15, 3))

    mcp = kp[..., _MCP, :]  # (..., 4, 3)
    palm_point = 0.4 * kp[..., 0, :] + 0.6 * mcp.mean(axis=-2)  # (..., 3)
    palm = palm_point + (_PALM_RADIUS_TO_MCP + SENSOR_PROTRUSION - TACTILE_RADII[0]) * normal
    knuckles = (
        mcp + (_PALM_RADIUS_TO_MCP + SENSOR_PROTRUSION - TACTILE_RADII[1:5, None]) * normal[..., None, :]
    )
    centres = np.concatenate([palm[..., None, :], knuckles, segments], axis=-2)  # (..., 20, 3)
    return centres, TACTILE_RADII.copy()
