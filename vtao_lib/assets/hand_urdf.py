"""URDF generation for the Shadow Hands from the parameter table in ``hand_model``.

Names: joints ``f"{prefix}{joint}"`` and links ``f"{prefix}{link}"``, prefix "rh_" (right) or "lh_" (left).
Collision and visual geometry are the table's primitives; each link's inertia is that of its shapes at
uniform density (principal axes written in ``<inertial><origin rpy>``).

With ``floating_base=True`` the root is a light ``base_anchor`` link followed by the chain
BASE_X, BASE_Y, BASE_Z (prismatic along the anchor's x, y, z), BASE_ROLL, BASE_PITCH, BASE_YAW (revolute
about the current x, y, z), then the forearm: the forearm pose in the anchor frame is
``Trans(x, y, z) @ Rx(roll) @ Ry(pitch) @ Rz(yaw)`` (intrinsic x-y-z angles).
"""

import os
import pathlib
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

from vtao_lib.assets.hand_model import (
    BASE_ANCHOR_LINK,
    BASE_JOINT_LIMITS,
    BASE_JOINT_NAMES,
    SIDE_PREFIX,
    LinkSpec,
    Shape,
    hand_links,
    quat_to_matrix,
)

FINGER_EFFORT = 1.0  # N m
WRIST_EFFORT = 5.0  # N m
BASE_FORCE = 200.0  # N, prismatic base joints
BASE_TORQUE = 50.0  # N m, revolute base joints
JOINT_VELOCITY = 10.0  # rad/s, hand and revolute base joints
BASE_SPEED = 2.0  # m/s, prismatic base joints
BASE_LINK_MASS = 0.05  # kg, each light link of the floating-base chain
_POINT_RADIUS = 0.01  # m, sphere used for the inertia of links without geometry
_RGBA = "0.72 0.72 0.76 1"


def _fmt(value: float) -> str:
    text = f"{float(value):.12g}"
    return "0" if text == "-0" else text


def _vec(values) -> str:
    return " ".join(_fmt(v) for v in values)


def _rpy(rot: np.ndarray) -> np.ndarray:
    """(3, 3) rotation -> URDF (roll, pitch, yaw) with rot = Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    pitch = np.arcsin(np.clip(-rot[2, 0], -1.0, 1.0))
    if abs(rot[2, 0]) < 1.0 - 1e-9:
        return np.array([np.arctan2(rot[2, 1], rot[2, 2]), pitch, np.arctan2(rot[1, 0], rot[0, 0])])
    return np.array([np.arctan2(-rot[1, 2], rot[1, 1]), pitch, 0.0])  # gimbal lock: yaw folded into roll


def _volume_and_unit_inertia(shape: Shape) -> tuple[float, np.ndarray]:
    """Volume and (3, 3) inertia per unit mass about the shape centre, in the shape frame (axis z)."""
    if shape.kind == "box":
        h = np.array(shape.size)  # half extents
        return 8.0 * h.prod(), np.diag(
            [h[1] ** 2 + h[2] ** 2, h[0] ** 2 + h[2] ** 2, h[0] ** 2 + h[1] ** 2]
        ) / 3.0
    if shape.kind == "sphere":
        (r,) = shape.size
        return 4.0 / 3.0 * np.pi * r**3, np.eye(3) * 0.4 * r**2
    r, half = shape.size
    length = 2.0 * half
    cyl = np.pi * r**2 * length
    if shape.kind == "cylinder":
        lateral = (3.0 * r**2 + length**2) / 12.0
        return cyl, np.diag([lateral, lateral, 0.5 * r**2])
    hemi = 2.0 / 3.0 * np.pi * r**3  # capsule: cylinder plus two hemispheres
    axial = cyl * 0.5 * r**2 + 2.0 * hemi * 0.4 * r**2
    lateral = cyl * (length**2 / 12.0 + r**2 / 4.0) + 2.0 * hemi * (
        0.4 * r**2 + length**2 / 4.0 + 3.0 * length * r / 8.0
    )
    volume = cyl + 2.0 * hemi
    return volume, np.diag([lateral, lateral, axial]) / volume


def link_inertia(mass: float, shapes: tuple[Shape, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Centre of mass (3,) and (3, 3) inertia about it, in the link frame, of uniformly dense shapes."""
    if not shapes:
        shapes = (Shape("sphere", (_POINT_RADIUS,)),)
    parts = [_volume_and_unit_inertia(s) for s in shapes]
    weights = np.array([v for v, _ in parts]) / sum(v for v, _ in parts)  # (n,) mass fractions
    centres = np.array([s.pos for s in shapes])  # (n, 3)
    com = weights @ centres
    inertia = np.zeros((3, 3))
    for w, (_, unit), shape, centre in zip(weights, parts, shapes, centres, strict=True):
        rot = quat_to_matrix(shape.quat)
        d = centre - com
        inertia += mass * w * (rot @ unit @ rot.T + d @ d * np.eye(3) - np.outer(d, d))
    return com, inertia


def _principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(3,) principal moments and (3, 3) proper rotation with inertia = axes @ diag(moments) @ axes.T."""
    if np.allclose(inertia, np.diag(np.diag(inertia)), rtol=0.0, atol=1e-12 * np.trace(inertia)):
        return np.diag(inertia).copy(), np.eye(3)
    principal, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 0] *= -1.0
    return principal, axes


def _origin(parent: ET.Element, xyz, rot: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=_vec(xyz), rpy=_vec(_rpy(rot)))


def _geometry(parent: ET.Element, shape: Shape) -> None:
    geometry = ET.SubElement(parent, "geometry")
    if shape.kind == "box":
        ET.SubElement(geometry, "box", size=_vec(2.0 * np.array(shape.size)))
    elif shape.kind == "sphere":
        ET.SubElement(geometry, "sphere", radius=_fmt(shape.size[0]))
    else:
        radius, half = shape.size
        ET.SubElement(geometry, shape.kind, radius=_fmt(radius), length=_fmt(2.0 * half))


def _add_link(robot: ET.Element, name: str, mass: float, shapes: tuple[Shape, ...]) -> None:
    link = ET.SubElement(robot, "link", name=name)
    com, inertia = link_inertia(mass, shapes)
    principal, axes = _principal_axes(inertia)
    inertial = ET.SubElement(link, "inertial")
    _origin(inertial, com, axes)
    ET.SubElement(inertial, "mass", value=_fmt(mass))
    ixx, iyy, izz = (_fmt(v) for v in principal)
    ET.SubElement(inertial, "inertia", ixx=ixx, ixy="0", ixz="0", iyy=iyy, iyz="0", izz=izz)
    for shape in shapes:
        for tag in ("visual", "collision"):
            element = ET.SubElement(link, tag)
            _origin(element, shape.pos, quat_to_matrix(shape.quat))
            _geometry(element, shape)
            if tag == "visual":
                ET.SubElement(ET.SubElement(element, "material", name="hand"), "color", rgba=_RGBA)


def _add_joint(robot: ET.Element, name: str, kind: str, parent: str, child: str, **spec) -> None:
    """spec: pos, rot (3, 3), axis, limits (lower, upper), effort, velocity."""
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)
    _origin(joint, spec["pos"], spec["rot"])
    ET.SubElement(joint, "axis", xyz=_vec(spec["axis"]))
    lower, upper = spec["limits"]
    ET.SubElement(
        joint,
        "limit",
        lower=_fmt(lower),
        upper=_fmt(upper),
        effort=_fmt(spec["effort"]),
        velocity=_fmt(spec["velocity"]),
    )
    ET.SubElement(joint, "dynamics", damping="0.0", friction="0.0")


def _add_base_chain(robot: ET.Element, prefix: str, forearm: str) -> None:
    """base_anchor -> BASE_X, BASE_Y, BASE_Z (prismatic) -> BASE_ROLL, BASE_PITCH, BASE_YAW -> forearm."""
    _add_link(robot, f"{prefix}{BASE_ANCHOR_LINK}", BASE_LINK_MASS, ())
    parent = f"{prefix}{BASE_ANCHOR_LINK}"
    for i, (name, limits) in enumerate(zip(BASE_JOINT_NAMES, BASE_JOINT_LIMITS, strict=True)):
        child = forearm if i == len(BASE_JOINT_NAMES) - 1 else f"{prefix}{name.lower()}"
        if child != forearm:
            _add_link(robot, child, BASE_LINK_MASS, ())
        prismatic = i < 3
        _add_joint(
            robot,
            f"{prefix}{name}",
            "prismatic" if prismatic else "revolute",
            parent,
            child,
            pos=(0.0, 0.0, 0.0),
            rot=np.eye(3),
            axis=np.eye(3)[i % 3],
            limits=limits,
            effort=BASE_FORCE if prismatic else BASE_TORQUE,
            velocity=BASE_SPEED if prismatic else JOINT_VELOCITY,
        )
        parent = child


def _add_hand_joint(robot: ET.Element, prefix: str, spec: LinkSpec) -> None:
    _add_joint(
        robot,
        f"{prefix}{spec.joint}",
        "revolute",
        f"{prefix}{spec.parent}",
        f"{prefix}{spec.name}",
        pos=spec.pos,
        rot=quat_to_matrix(spec.quat),
        axis=spec.axis,
        limits=spec.limits,
        effort=WRIST_EFFORT if spec.joint.startswith("WR") else FINGER_EFFORT,
        velocity=JOINT_VELOCITY,
    )


def hand_urdf(side: str, *, floating_base: bool) -> str:
    """The URDF text of one hand (pretty-printed, one element per line)."""
    links = hand_links(side)
    prefix = SIDE_PREFIX[side]
    robot = ET.Element("robot", name=f"shadow_hand_{side}")
    root, *rest = links
    if floating_base:
        _add_base_chain(robot, prefix, f"{prefix}{root.name}")
    _add_link(robot, f"{prefix}{root.name}", root.mass, root.shapes)
    for spec in rest:
        _add_link(robot, f"{prefix}{spec.name}", spec.mass, spec.shapes)
        _add_hand_joint(robot, prefix, spec)
    ET.indent(robot, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_hand_urdf(side: str, path, *, floating_base: bool) -> pathlib.Path:
    """Write the URDF of one hand atomically (temporary file, then os.replace); returns the path."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = hand_urdf(side, floating_base=floating_base)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "w") as stream:
            stream.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path
