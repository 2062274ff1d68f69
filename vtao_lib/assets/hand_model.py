"""Shadow Hand parameter table (both sides) and a vectorised numpy forward kinematics.

Numbers (link offsets, joint axes, ranges, capsule/box sizes) follow the OpenAI Shadow Hand MJCF
(gymnasium-robotics ``envs/assets/hand/robot.xml``, MIT licence). Where the MJCF uses meshes, primitives
were sized from the mesh extents: the forearm (two cylinders) and the knuckles (a palm-side pad that
bridges the palm box and the proximal capsule, so that the knuckle tactile sensors can be touched).
``thbase`` and ``thhub`` have no geometry (as in the MJCF).

Frames (hand base = forearm frame, at q = 0):
- fingers point along +z (``FINGER_DIRECTION``); the palm faces -y (``PALM_NORMAL``, fingers flex
  towards -y); +y is the back of the hand;
- right hand: thumb and first finger on +x, little finger on -x; left hand: thumb on -x;
- the forearm origin is 0.256 m before the wrist joint WRJ1 (wrist link origin at (0, 0, 0.256)); the palm
  link origin (WRJ0) is at (0, 0, 0.290); the forearm geometry (one cylinder of radius 0.03 on the z axis)
  spans z = 0.04 .. 0.245; the base's centre of mass is not at its origin. The forearm is slimmer than the
  Shadow motor forearm (radius 0.068): a person's wrist-end forearm, so that the left forearm neither hits
  the bottle in the pre-grasp nor hides the scene from the head camera.
- the left hand is the mirror image of the right hand through the forearm frame's y-z plane (x = 0,
  the plane spanned by the finger direction and the palm normal): for the same q its link positions are
  those of the right hand with x negated, and its link rotations are ``MIRROR @ R @ MIRROR``.

Tactile sensors (``TACTILE_SENSORS``, 20 per hand, this order is shared with the dataset code):
 0 palm (palm, lfmetacarpal); 1-4 ffknuckle, mfknuckle, rfknuckle, lfknuckle;
 5-7 thumb proximal (thbase, thproximal), middle (thhub, thmiddle), distal (thdistal);
 8-10 ff, 11-13 mf, 14-16 rf, 17-19 lf: proximal, middle, distal.

Keypoints (``KEYPOINT_NAMES``, 21): 0 wrist (palm link origin, on the WRJ0 axis); then for each digit in
the order thumb, ff, mf, rf, lf: the proximal link origin (thumb: CMC, fingers: MCP), the middle link
origin, the distal link origin and the fingertip (far end of the distal capsule, on its axis).
"""

import functools
from dataclasses import dataclass, replace

import numpy as np

JOINT_NAMES = (
    "WRJ1", "WRJ0",
    "FFJ3", "FFJ2", "FFJ1", "FFJ0",
    "MFJ3", "MFJ2", "MFJ1", "MFJ0",
    "RFJ3", "RFJ2", "RFJ1", "RFJ0",
    "LFJ4", "LFJ3", "LFJ2", "LFJ1", "LFJ0",
    "THJ4", "THJ3", "THJ2", "THJ1", "THJ0",
)  # fmt: skip
COUPLED_JOINTS = {"FFJ0": "FFJ1", "MFJ0": "MFJ1", "RFJ0": "RFJ1", "LFJ0": "LFJ1"}
ACTUATED_JOINT_NAMES = tuple(name for name in JOINT_NAMES if name not in COUPLED_JOINTS)

BASE_JOINT_NAMES = ("BASE_X", "BASE_Y", "BASE_Z", "BASE_ROLL", "BASE_PITCH", "BASE_YAW")
BASE_JOINT_LIMITS = np.array([[-0.15, 0.15]] * 3 + [[-np.pi / 2, np.pi / 2]] * 3)  # (6, 2) m, rad
BASE_ANCHOR_LINK = "base_anchor"

FINGERTIP_LINKS = ("thdistal", "ffdistal", "mfdistal", "rfdistal", "lfdistal")
FINGER_DIRECTION = np.array([0.0, 0.0, 1.0])  # (3,) in the forearm frame, q = 0
PALM_NORMAL = np.array([0.0, -1.0, 0.0])  # (3,) in the forearm frame, q = 0
MIRROR = np.diag([-1.0, 1.0, 1.0])  # (3, 3) right <-> left reflection (x -> -x)

SIDE_PREFIX = {"right": "rh_", "left": "lh_"}

TACTILE_SENSORS = (
    ("palm", ("palm", "lfmetacarpal")),
    ("ffknuckle", ("ffknuckle",)),
    ("mfknuckle", ("mfknuckle",)),
    ("rfknuckle", ("rfknuckle",)),
    ("lfknuckle", ("lfknuckle",)),
    ("thproximal", ("thbase", "thproximal")),
    ("thmiddle", ("thhub", "thmiddle")),
    ("thdistal", ("thdistal",)),
    *(
        (f"{f}{seg}", (f"{f}{seg}",))
        for f in ("ff", "mf", "rf", "lf")
        for seg in ("proximal", "middle", "distal")
    ),
)

_DIGITS = ("th", "ff", "mf", "rf", "lf")
KEYPOINT_NAMES = ("wrist",) + tuple(
    f"{d}_{p}" for d in _DIGITS for p in ("proximal", "middle", "distal", "tip")
)

_IDENTITY_QUAT = (1.0, 0.0, 0.0, 0.0)
_HALF_SQRT2 = float(np.sqrt(0.5))
_O, _X, _Y, _Z = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Shape:
    """A primitive in its link frame; sizes as in MJCF (half extents, capsule/cylinder half length)."""

    kind: str  # "box" (hx, hy, hz) | "capsule" (r, half_len) | "cylinder" (r, half_len) | "sphere" (r,)
    size: tuple[float, ...]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = _IDENTITY_QUAT  # (w, x, y, z)


@dataclass(frozen=True)
class LinkSpec:
    """One link and the revolute joint to its parent (the root link has neither parent nor joint)."""

    name: str
    parent: str | None
    joint: str | None
    pos: tuple[float, float, float]  # joint origin in the parent link frame
    quat: tuple[float, float, float, float]  # (w, x, y, z) child frame orientation in the parent frame
    axis: tuple[float, float, float]  # unit joint axis in the child frame
    limits: tuple[float, float]  # rad
    mass: float  # kg
    shapes: tuple[Shape, ...]  # collision and visual geometry


def _capsule_z(radius: float, half_len: float) -> Shape:
    return Shape("capsule", (radius, half_len), (0.0, 0.0, half_len))


def _link(name, parent, joint, pos, axis, limits, mass, shapes=(), quat=_IDENTITY_QUAT) -> LinkSpec:
    unit_axis = tuple(float(a) for a in np.asarray(axis) / np.linalg.norm(axis))
    return LinkSpec(name, parent, joint, pos, quat, unit_axis, limits, mass, tuple(shapes))


def _finger(f: str, parent: str, knuckle_pos: tuple[float, float, float]) -> list[LinkSpec]:
    """Knuckle (J3 abduction), proximal (J2), middle (J1) and distal (J0) of a finger."""
    j, flex = f.upper(), (0.0, 1.571)
    pad = Shape("box", (0.009, 0.0111, 0.006), (0.0, 0.0, -0.004))
    proximal, middle, distal = (
        _capsule_z(0.01, 0.0225),
        _capsule_z(0.00805, 0.0125),
        _capsule_z(0.00705, 0.012),
    )
    return [
        _link(f"{f}knuckle", parent, f"{j}J3", knuckle_pos, _Y, (-0.349, 0.349), 0.008, [pad]),
        _link(f"{f}proximal", f"{f}knuckle", f"{j}J2", _O, _X, flex, 0.014, [proximal]),
        _link(f"{f}middle", f"{f}proximal", f"{j}J1", (0, 0, 0.045), _X, flex, 0.012, [middle]),
        _link(f"{f}distal", f"{f}middle", f"{j}J0", (0, 0, 0.025), _X, flex, 0.010, [distal]),
    ]


def _thumb() -> list[LinkSpec]:
    """Thumb base rotation (J4), proximal (J3), hub (J2), middle (J1), distal (J0)."""
    half = 0.785 / 2
    base_quat = (float(np.cos(half)), 0.0, float(np.sin(half)), 0.0)  # 0.785 rad about +y
    proximal, middle, distal = _capsule_z(0.013, 0.019), _capsule_z(0.011, 0.016), _capsule_z(0.00918, 0.013)
    return [
        _link(
            "thbase",
            "palm",
            "THJ4",
            (0.034, -0.009, 0.029),
            (0, 0, -1),
            (-1.047, 1.047),
            0.01,
            quat=base_quat,
        ),
        _link("thproximal", "thbase", "THJ3", _O, _X, (0.0, 1.222), 0.016, [proximal]),
        _link("thhub", "thproximal", "THJ2", (0, 0, 0.038), _X, (-0.209, 0.209), 0.005),
        _link("thmiddle", "thhub", "THJ1", _O, _Y, (-0.524, 0.524), 0.016, [middle]),
        _link("thdistal", "thmiddle", "THJ0", (0, 0, 0.032), _Y, (-1.571, 0.0), 0.016, [distal]),
    ]


def _right_hand() -> tuple[LinkSpec, ...]:
    """The right-hand table; links after the root are in JOINT_NAMES order."""
    forearm = (Shape("cylinder", (0.03, 0.1025), (0.0, 0.0, 0.1425)),)
    wrist = (Shape("capsule", (0.015, 0.01), quat=(_HALF_SQRT2, _HALF_SQRT2, 0.0, 0.0)),)  # axis along y
    palm = (
        Shape("box", (0.032, 0.0111, 0.049), (0.011, 0.0, 0.038)),
        Shape("box", (0.011, 0.0111, 0.025), (-0.032, 0.0, 0.014)),
    )
    metacarpal = (Shape("box", (0.0095, 0.0111, 0.025), (-0.0165, 0.0, 0.01)),)
    lf_axis = (0.571, 0.0, 0.821)  # normalised by _link
    return (
        _link("forearm", None, None, _O, _Z, (0.0, 0.0), 0.5, forearm),
        _link("wrist", "forearm", "WRJ1", (0, 0, 0.256), _Y, (-0.489, 0.14), 0.1, wrist),
        _link("palm", "wrist", "WRJ0", (0, 0, 0.034), _X, (-0.698, 0.489), 0.3, palm),
        *_finger("ff", "palm", (0.033, 0.0, 0.095)),
        *_finger("mf", "palm", (0.011, 0.0, 0.099)),
        *_finger("rf", "palm", (-0.011, 0.0, 0.095)),
        _link("lfmetacarpal", "palm", "LFJ4", (-0.017, 0, 0.044), lf_axis, (0.0, 0.785), 0.03, metacarpal),
        *_finger("lf", "lfmetacarpal", (-0.017, 0.0, 0.044)),
        *_thumb(),
    )


def _mirror_pos(p):
    return (-p[0], p[1], p[2])


def _mirror_quat(q):
    """Rotation R -> MIRROR R MIRROR: the axis (a pseudo-vector) maps to (ax, -ay, -az)."""
    return (q[0], q[1], -q[2], -q[3])


def _mirror_link(spec: LinkSpec) -> LinkSpec:
    shapes = tuple(replace(s, pos=_mirror_pos(s.pos), quat=_mirror_quat(s.quat)) for s in spec.shapes)
    axis = (spec.axis[0], -spec.axis[1], -spec.axis[2])
    return replace(spec, pos=_mirror_pos(spec.pos), quat=_mirror_quat(spec.quat), axis=axis, shapes=shapes)


@functools.cache
def hand_links(side: str) -> tuple[LinkSpec, ...]:
    """The parameter table of one hand: the forearm (root) then one link per joint in JOINT_NAMES order."""
    if side == "right":
        return _right_hand()
    if side == "left":
        return tuple(_mirror_link(spec) for spec in _right_hand())
    raise ValueError(f"side must be 'right' or 'left', got {side!r}")


LINK_NAMES = tuple(spec.name for spec in _right_hand())
JOINT_LIMITS = np.array([spec.limits for spec in _right_hand()[1:]])  # (24, 2) rad
for _array in (JOINT_LIMITS, BASE_JOINT_LIMITS, FINGER_DIRECTION, PALM_NORMAL, MIRROR):
    _array.flags.writeable = False


def quat_to_matrix(quat) -> np.ndarray:
    """(w, x, y, z) unit quaternion -> (3, 3) rotation matrix."""
    w, x, y, z = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True)
class _Chain:
    """Arrays for the vectorised FK; joint i moves link i + 1."""

    rot: np.ndarray  # (24, 3, 3) fixed joint-origin rotations
    rot_k: np.ndarray  # (24, 3, 3) rot @ skew(axis)
    rot_k2: np.ndarray  # (24, 3, 3) rot @ skew(axis)^2
    pos: np.ndarray  # (24, 3) joint origins in the parent frames
    levels: tuple[tuple[np.ndarray, np.ndarray], ...]  # per tree depth: (link indices, parent indices)
    keypoint_links: np.ndarray  # (21,) link index of each keypoint
    keypoint_local: np.ndarray  # (21, 3) keypoint in its link frame


def _tree_levels(parents: list[int]) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    depth = [0] * len(parents)
    for i in range(1, len(parents)):
        depth[i] = depth[parents[i]] + 1
    levels = []
    for d in range(1, max(depth) + 1):
        idx = np.array([i for i in range(len(parents)) if depth[i] == d])
        levels.append((idx, np.array([parents[i] for i in idx])))
    return tuple(levels)


def _capsule_tip(spec: LinkSpec) -> np.ndarray:
    """Far end (along +z) of the link's capsule, in the link frame."""
    (shape,) = spec.shapes
    radius, half_len = shape.size
    return np.array(shape.pos) + np.array([0.0, 0.0, half_len + radius])


def _keypoints(links: tuple[LinkSpec, ...]) -> tuple[np.ndarray, np.ndarray]:
    index = {spec.name: i for i, spec in enumerate(links)}
    names, local = ["palm"], [np.zeros(3)]
    for d in _DIGITS:
        segs = [f"{d}proximal", f"{d}middle", f"{d}distal"]
        names += segs + [f"{d}distal"]
        local += [np.zeros(3)] * 3 + [_capsule_tip(links[index[f"{d}distal"]])]
    return np.array([index[n] for n in names]), np.array(local)


@functools.cache
def _chain(side: str) -> _Chain:
    links = hand_links(side)
    index = {spec.name: i for i, spec in enumerate(links)}
    joints = links[1:]
    rot = np.array([quat_to_matrix(s.quat) for s in joints])  # (24, 3, 3)
    skew = np.array([_skew(np.array(s.axis)) for s in joints])  # (24, 3, 3)
    parents = [0] + [index[s.parent] for s in joints]
    kp_links, kp_local = _keypoints(links)
    return _Chain(
        rot=rot,
        rot_k=rot @ skew,
        rot_k2=rot @ skew @ skew,
        pos=np.array([s.pos for s in joints], dtype=float),
        levels=_tree_levels(parents),
        keypoint_links=kp_links,
        keypoint_local=kp_local,
    )


def _world_transforms(q, side: str) -> np.ndarray:
    """(..., 24) joint angles -> (..., 25, 4, 4) link frames in the forearm frame (LINK_NAMES order)."""
    chain = _chain(side)
    q = np.asarray(q, dtype=float)  # (..., 24)
    if q.shape[-1] != len(JOINT_NAMES):
        raise ValueError(f"q must have shape (..., {len(JOINT_NAMES)}), got {q.shape}")
    s = np.sin(q)[..., None, None]  # (..., 24, 1, 1)
    c = np.cos(q)[..., None, None]
    local = np.zeros(q.shape[:-1] + (len(LINK_NAMES), 4, 4))  # (..., 25, 4, 4)
    local[..., 0, :, :] = np.eye(4)
    local[..., 1:, :3, :3] = chain.rot + s * chain.rot_k + (1.0 - c) * chain.rot_k2  # Rodrigues
    local[..., 1:, :3, 3] = chain.pos
    local[..., 1:, 3, 3] = 1.0
    world = local.copy()
    for idx, parent in chain.levels:
        world[..., idx, :, :] = world[..., parent, :, :] @ local[..., idx, :, :]
    return world


def forward_kinematics(q, side: str) -> dict[str, np.ndarray]:
    """Link frames of one hand in its forearm (base) frame.

    q: (..., 24) joint angles in JOINT_NAMES order (rad); coupling is not applied.
    Returns {link name without prefix: (..., 4, 4) homogeneous transform} for every link in LINK_NAMES.
    """
    world = _world_transforms(q, side)  # (..., 25, 4, 4)
    return {name: world[..., i, :, :] for i, name in enumerate(LINK_NAMES)}


def keypoints(q, side: str) -> np.ndarray:
    """(..., 24) joint angles -> (..., 21, 3) keypoints in the forearm frame, in KEYPOINT_NAMES order."""
    chain = _chain(side)
    frames = _world_transforms(q, side)[..., chain.keypoint_links, :, :]  # (..., 21, 4, 4)
    rotated = np.einsum("...kij,kj->...ki", frames[..., :3, :3], chain.keypoint_local)  # (..., 21, 3)
    return rotated + frames[..., :3, 3]
