"""Write a :class:`~vtao_lib.assets.bottles.Bottle` as a PyBullet URDF and load it.

Links: "body" (base, bottle frame) and "cap", joined by the continuous joint "cap_joint" about +z at
``bottle.cap_joint_xyz``. PyBullet treats "continuous" as JOINT_REVOLUTE without a limit constraint.
Load with :data:`LOAD_FLAGS` (see :func:`load_bottle_urdf`): without URDF_USE_IMPLICIT_CYLINDER,
PyBullet turns URDF cylinders into 32-sided convex hulls, and the cap's contact normals stop being radial.
"""

from __future__ import annotations

import os
import pathlib
import re
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import pybullet
import trimesh

from vtao_lib.assets.bottles import Bottle

LOAD_FLAGS = pybullet.URDF_USE_IMPLICIT_CYLINDER
CAP_RGBA = (0.95, 0.45, 0.10, 1.0)  # orange, against the blue-ish bodies
MARKER_RGBA = (1.0, 1.0, 1.0, 1.0)  # white L-shaped stripe along the cap's +x: rotation shows in renders
CAP_LIMITS = {"lower": "-1e9", "upper": "1e9", "effort": "0", "velocity": "100"}
_MARKER_THICKNESS = 0.0008  # m, half sunk into the cap surface
_NAME = re.compile(r"[A-Za-z0-9_.-]+")


def solid_cylinder_inertia(mass: float, radius: float, height: float) -> np.ndarray:
    """(3,) principal moments (ixx, iyy, izz) of a solid z-aligned cylinder about its centre of mass."""
    side = mass * (3.0 * radius**2 + height**2) / 12.0
    return np.array([side, side, 0.5 * mass * radius**2])


def _fmt(values: Sequence[float]) -> str:
    """Space-separated floats, with round-off below 1e-12 printed as 0."""
    return " ".join(f"{0.0 if abs(v) < 1e-12 else float(v):.9g}" for v in values)


def _origin(parent: ET.Element, xyz: Sequence[float]) -> None:
    ET.SubElement(parent, "origin", xyz=_fmt(xyz), rpy="0 0 0")


def _inertial(link: ET.Element, mass: float, com: Sequence[float], moments: np.ndarray) -> None:
    inertial = ET.SubElement(link, "inertial")
    _origin(inertial, com)
    ET.SubElement(inertial, "mass", value=_fmt([mass]))
    ixx, iyy, izz = (_fmt([m]) for m in moments)
    ET.SubElement(inertial, "inertia", ixx=ixx, iyy=iyy, izz=izz, ixy="0", ixz="0", iyz="0")


def _visual(link: ET.Element, name: str, xyz: Sequence[float], rgba: Sequence[float], **geometry) -> None:
    """One visual element; geometry is {tag: attributes}, e.g. mesh={"filename": "body.obj"}."""
    visual = ET.SubElement(link, "visual", name=name)
    _origin(visual, xyz)
    shape = ET.SubElement(visual, "geometry")
    for tag, attributes in geometry.items():
        ET.SubElement(shape, tag, attributes)
    material = ET.SubElement(visual, "material", name=f"{name}_color")
    ET.SubElement(material, "color", rgba=_fmt(rgba))


def _collision(link: ET.Element, xyz: Sequence[float], **geometry) -> None:
    collision = ET.SubElement(link, "collision")
    _origin(collision, xyz)
    shape = ET.SubElement(collision, "geometry")
    for tag, attributes in geometry.items():
        ET.SubElement(shape, tag, attributes)


def _body_link(robot: ET.Element, bottle: Bottle, mass: float) -> None:
    """Base link in the bottle frame; its COM is the body mesh's volume centroid."""
    link = ET.SubElement(robot, "link", name="body")
    moments = solid_cylinder_inertia(mass, bottle.body_radius, bottle.body_height)
    _inertial(link, mass, bottle.body.center_mass, moments)
    _visual(link, "body", (0, 0, 0), bottle.body_rgba, mesh={"filename": "body.obj"})
    if bottle.body_collision is None:
        _collision(link, (0, 0, 0), mesh={"filename": "body_hull.obj"})
        return
    for cyl in bottle.body_collision:
        _collision(
            link, (0, 0, cyl.z_center), cylinder={"radius": _fmt([cyl.radius]), "length": _fmt([cyl.length])}
        )


def _cap_link(robot: ET.Element, bottle: Bottle, mass: float) -> None:
    """Cap link; its frame is the joint frame (centre of the cap's bottom face)."""
    link = ET.SubElement(robot, "link", name="cap")
    joint = bottle.cap_joint_xyz  # (3,)
    r, h = bottle.cap_radius, bottle.cap_height
    _inertial(link, mass, (0, 0, 0.5 * h), solid_cylinder_inertia(mass, r, h))
    _visual(link, "cap", -joint, CAP_RGBA, mesh={"filename": "cap.obj"})
    t = _MARKER_THICKNESS
    _visual(link, "marker_top", (0.55 * r, 0, h), MARKER_RGBA, box={"size": _fmt([0.9 * r, 0.2 * r, t])})
    _visual(link, "marker_side", (r, 0, 0.5 * h), MARKER_RGBA, box={"size": _fmt([t, 0.2 * r, 0.9 * h])})
    _collision(link, (0, 0, 0.5 * h), cylinder={"radius": _fmt([r]), "length": _fmt([h])})


def _cap_joint(robot: ET.Element, bottle: Bottle) -> None:
    joint = ET.SubElement(robot, "joint", name="cap_joint", type="continuous")
    ET.SubElement(joint, "parent", link="body")
    ET.SubElement(joint, "child", link="cap")
    _origin(joint, bottle.cap_joint_xyz)
    ET.SubElement(joint, "axis", xyz="0 0 1")
    ET.SubElement(joint, "limit", CAP_LIMITS)


def bottle_urdf_text(bottle: Bottle, *, body_mass: float = 0.15, cap_mass: float = 0.01) -> str:
    """The URDF document, one element per line, mesh paths relative to its own directory."""
    robot = ET.Element("robot", name=bottle.name)
    _body_link(robot, bottle, body_mass)
    _cap_link(robot, bottle, cap_mass)
    _cap_joint(robot, bottle)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def _write_atomic(path: pathlib.Path, text: str) -> None:
    """Write text to a temporary file beside path, then rename it over path."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def _obj_text(mesh: trimesh.Trimesh) -> str:
    return trimesh.exchange.obj.export_obj(
        mesh, include_normals=False, include_color=False, include_texture=False
    )


def write_bottle_urdf(
    bottle: Bottle, out_dir: str | pathlib.Path, *, body_mass: float = 0.15, cap_mass: float = 0.01
) -> pathlib.Path:
    """Write body.obj, cap.obj (visual; body_hull.obj too for mesh bodies) and <name>.urdf; return the URDF.

    Masses in kg; each link's inertia is that of a solid cylinder of its nominal radius and height.
    One bottle per directory: the mesh file names are fixed. The URDF is written last.
    """
    if not _NAME.fullmatch(bottle.name):
        raise ValueError(f"bottle name {bottle.name!r} must match {_NAME.pattern} (it names the URDF file)")
    if body_mass <= 0 or cap_mass <= 0:
        raise ValueError(f"masses must be positive, got body_mass={body_mass}, cap_mass={cap_mass}")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _write_atomic(out / "body.obj", _obj_text(bottle.body))
    _write_atomic(out / "cap.obj", _obj_text(bottle.cap))
    if bottle.body_collision is None:
        _write_atomic(out / "body_hull.obj", _obj_text(bottle.body.convex_hull))
    path = out / f"{bottle.name}.urdf"
    _write_atomic(path, bottle_urdf_text(bottle, body_mass=body_mass, cap_mass=cap_mass))
    return path


def load_bottle_urdf(
    urdf_path: str | pathlib.Path,
    *,
    position: Sequence[float] = (0.0, 0.0, 0.0),
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    fixed_base: bool = False,
    cap_friction_torque: float = 0.0,
    client: int = 0,
) -> int:
    """loadURDF with implicit cylinders; position/orientation place the body link (bottle) frame.

    PyBullet's default velocity motor would hold the cap still; it is replaced by a zero-velocity
    motor of at most cap_friction_torque (N m), i.e. Coulomb-like joint friction (0: the cap spins
    freely). PyBullet's getBasePositionAndOrientation and resetBasePositionAndOrientation use the
    body's centre of mass instead, which sits above the bottle frame's origin.
    """
    body_id = pybullet.loadURDF(
        str(urdf_path),
        basePosition=position,
        baseOrientation=orientation,
        useFixedBase=fixed_base,
        flags=LOAD_FLAGS,
        physicsClientId=client,
    )
    pybullet.setJointMotorControl2(
        body_id,
        0,
        pybullet.VELOCITY_CONTROL,
        targetVelocity=0.0,
        force=cap_friction_torque,
        physicsClientId=client,
    )
    return body_id
