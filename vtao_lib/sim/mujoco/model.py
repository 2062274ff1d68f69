"""The bottle-cap scene as a MuJoCo model, built through ``mujoco.MjSpec`` from the same tables as the URDFs.

Same links, primitive shapes, masses and inertias (``hand_urdf.link_inertia``), joint axes and limits as the
PyBullet hands; finger link inertia scaled by ``finger_inertia_scale`` as there. The distal J0 of FF, MF,
RF and LF follows J1 through a joint equality as stiff as the contacts (the OpenAI Shadow MJCF couples them
with a fixed tendon; MuJoCo's default, softer equality let a pressed distal link bend 0.24 rad off J1);
the other 20 joints have position actuators. The left hand hangs on the 6-DoF base chain of the URDF
(``base_anchor`` -> x, y, z slides -> roll, pitch, yaw hinges -> forearm); the arm carries its weight
(``gravcomp``), where PyBullet adds the weight to the z force. The bottle is welded to the world in stage 1
and free in stage 2; the cap turns on a hinge with Coulomb friction (``frictionloss``) made stiff by its
own ``solref``/``solimp`` (MuJoCo's default friction constraint lets a torque below it creep the cap).

Motors: a position actuator of gain ``position_kp`` limited to the motor force, and joint damping
``motor_damping x force / finger_max_speed``: a motor at full force moves its joint at most
``finger_max_speed`` (a real motor's back-EMF), the analogue of PyBullet's motor speed limit.

Collision pairs: only those that can touch reach the narrow phase (each exclusion says why it cannot).
A hand never collides with itself (as ``hand_self_collision: false``); the two hands collide with each other
and with the bottle and cap; the bottle stands on the table's box; the hands meet the table as its top face,
a plane (the box's bounding sphere covered every hand geom, so 47 hand-table pairs went to the narrow phase
every substep), the right hand only when its reach from its fixed root can come down to the table top
(``right_reaches_table``); the cap never collides with its own body (``spec.add_exclude`` in stage 1,
MuJoCo's parent-child filter in stage 2).
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from vtao_lib.assets.bottle_urdf import CAP_RGBA, MARKER_RGBA, solid_cylinder_inertia
from vtao_lib.assets.bottles import Bottle
from vtao_lib.assets.hand_model import (
    BASE_ANCHOR_LINK,
    BASE_JOINT_LIMITS,
    BASE_JOINT_NAMES,
    COUPLED_JOINTS,
    SIDE_PREFIX,
    hand_links,
)
from vtao_lib.assets.hand_urdf import BASE_LINK_MASS, link_inertia
from vtao_lib.config import EnvConfig
from vtao_lib.sim.backend import TABLE_HALF_EXTENTS
from vtao_lib.sim.camera import HeadCamera
from vtao_lib.sim.hand_geometry import FINGER_LINKS

# Collision bits: two geoms collide when one's contype meets the other's conaffinity. Hands never collide
# with themselves. The table is two geoms: its box for the bottle, its top face as a plane for the hands
# (the right hand's only when it can reach it, "table_top_right").
CONTYPE = {"right": 1, "left": 2, "object": 4, "table": 16, "table_top": 8, "table_top_right": 8}
CONAFFINITY = {"right": 2, "left": 0, "object": 7, "table": 4, "table_top": 2, "table_top_right": 1 | 2}
TABLE_CLEARANCE = 0.01  # m the right hand's reach bound must stay above the table top for the exclusion
HAND_RGBA = (0.72, 0.72, 0.76, 1.0)
TABLE_RGBA = (0.55, 0.45, 0.35, 1.0)
BASE_SATURATION = (0.005, 0.02)  # m and rad off target at which the base motors reach their force limit
BASE_SPEED = 0.3  # m/s and rad/s the base moves at full force (base_rate_limit x control_hz at 15 Hz)
_GEOM = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
}


def camera_quat(camera: HeadCamera) -> np.ndarray:
    """(w, x, y, z) of a MuJoCo camera (x right, y up, looking along -z) with the head camera's pose."""
    rot = camera.rotation()  # [3, 3] columns: right, down, forward (OpenCV)
    mj = np.stack([rot[:, 0], -rot[:, 1], -rot[:, 2]], axis=1)
    x, y, z, w = Rotation.from_matrix(mj).as_quat()
    return np.array([w, x, y, z])


def hand_reach(side: str) -> float:
    """An upper bound (m) of how far any point of a hand's geoms can be from its root link's origin, at any
    joint angles: along each link's chain the joint offsets add up, then the farthest point of its shapes."""
    links = hand_links(side)
    chain = {links[0].name: 0.0}
    reach = 0.0
    for link in links:
        if link.parent is not None:
            chain[link.name] = chain[link.parent] + float(np.linalg.norm(link.pos))
        for shape in link.shapes:
            reach = max(reach, chain[link.name] + float(np.linalg.norm(shape.pos)) + _shape_radius(shape))
    return reach


def _shape_radius(shape) -> float:
    """Radius (m) of the smallest sphere about a shape's centre that holds it."""
    if shape.kind == "box":
        return float(np.linalg.norm(shape.size))
    if shape.kind in ("capsule", "cylinder"):
        radius, half_length = shape.size
        return half_length + radius if shape.kind == "capsule" else float(np.hypot(radius, half_length))
    return float(shape.size[0])  # sphere


def right_reaches_table(right_root: np.ndarray) -> bool:
    """Whether any right-hand geom could touch the table top (z = 0) from the root at ``right_root`` [3]
    (world, m; the forearm is fixed there for the episode), within ``TABLE_CLEARANCE``."""
    return float(right_root[2]) - hand_reach("right") <= TABLE_CLEARANCE


def build_model(cfg: EnvConfig, stage: int, bottle: Bottle, right_root: np.ndarray) -> mujoco.MjModel:
    """The compiled scene of one bottle with the right forearm fixed at ``right_root`` [3] (world, m; the
    pre-grasp's); hands first, so their addresses are those of every bottle."""
    spec = mujoco.MjSpec()
    spec.modelname = f"bottle_cap_{bottle.name}"
    spec.compiler.degree = False  # joint ranges in rad, as in the parameter table
    spec.visual.quality.offsamples = 0  # no multisampling: TinyRenderer's pictures have none either
    _options(spec, cfg)
    world = spec.worldbody
    world.add_light(
        name="sun", pos=[0.0, -0.3, 1.5], dir=[0.1, 0.2, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    world.add_light(
        name="fill", pos=[-0.5, 0.0, 1.0], dir=[0.5, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )
    camera = HeadCamera()
    world.add_camera(name="head", pos=camera.eye, quat=camera_quat(camera), fovy=camera.fov_deg)
    world.add_geom(  # the bottle stands on it
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=TABLE_HALF_EXTENTS,
        pos=[0.0, 0.0, -TABLE_HALF_EXTENTS[2]],
        rgba=TABLE_RGBA,
        **_surface(cfg, "table"),
    )
    world.add_geom(  # its top face for the hands, unbounded (an episode ends before anything leaves the box)
        name="table_top",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[TABLE_HALF_EXTENTS[0], TABLE_HALF_EXTENTS[1], 0.05],
        group=3,
        **_surface(cfg, "table_top_right" if right_reaches_table(right_root) else "table_top"),
    )
    _add_hand(spec, cfg, "right", floating_base=False)
    _add_hand(spec, cfg, "left", floating_base=True)
    _add_bottle(spec, cfg, stage, bottle)
    if stage == 1:  # welded to the world, the body escapes MuJoCo's parent-child filter: the cap turns on its
        spec.add_exclude(bodyname1="bottle", bodyname2="cap")  # hinge, the thread is the joint's friction
    return spec.compile()


def _options(spec: mujoco.MjSpec, cfg: EnvConfig) -> None:
    mj, opt = cfg.mujoco, spec.option
    opt.timestep = 1.0 / mj.physics_hz
    opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{mj.integrator.upper()}")
    opt.cone = getattr(mujoco.mjtCone, f"mjCONE_{mj.cone.upper()}")
    opt.impratio = mj.impratio
    opt.iterations = mj.solver_iterations
    opt.noslip_iterations = mj.noslip_iterations
    opt.gravity = [0.0, 0.0, -9.81]
    opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE  # the hands' 55-61 dofs in separate chains


SKIN_SOLMIX = 1000.0  # a hand geom's weight in a contact's mixed solimp: its skin's impedance, to 0.1 %


def _surface(cfg: EnvConfig, group: str) -> dict:
    """Contact attributes of a geom of ``group`` ("right", "left" or "object"). A hand geom carries the
    skin's impedance (``skin_solimp``), which outweighs (``solmix``) whatever it touches: a pad's force
    rises over its own compliance, against a rigid bottle or table as against the other hand."""
    mj = cfg.mujoco
    hand = group in ("right", "left")
    surface = {
        "contype": CONTYPE[group],
        "conaffinity": CONAFFINITY[group],
        "condim": mj.condim if hand else 3,
        "friction": [cfg.physics.lateral_friction, mj.torsional_friction, 0.0001],
        "solref": list(mj.contact_solref),
        "solimp": [*(mj.skin_solimp if hand else mj.contact_solimp), 0.5, 2.0],
    }
    if hand and list(mj.skin_solimp) != list(mj.contact_solimp):  # equal: MuJoCo's even mix, bit for bit
        surface["solmix"] = SKIN_SOLMIX
    return surface


def _cap_surface(cfg: EnvConfig) -> dict:
    """The cap's contact, which wins over the touching hand geom's (priority): torsional friction included,
    and the skin's impedance (only hands touch the cap).

    PyBullet's compliant cap (``cap_contact_stiffness``) is not copied: as MuJoCo's direct (-6000 N/m, -40
    N·s/m) ``solref`` it let random actions press fingertips 10-12 mm into the cap (README "MuJoCo backend").
    """
    surface = _surface(cfg, "object")
    surface.update(priority=1, condim=cfg.mujoco.condim, solimp=[*cfg.mujoco.skin_solimp, 0.5, 2.0])
    return surface


def _inertial(body, mass: float, com, inertia: np.ndarray) -> None:
    body.explicitinertial = True
    body.mass = mass
    body.ipos = list(com)
    body.fullinertia = [
        inertia[0, 0],
        inertia[1, 1],
        inertia[2, 2],
        inertia[0, 1],
        inertia[0, 2],
        inertia[1, 2],
    ]


def _add_hand(spec: mujoco.MjSpec, cfg: EnvConfig, side: str, floating_base: bool) -> None:
    phys, prefix = cfg.physics, SIDE_PREFIX[side]
    root, *rest = hand_links(side)
    parent = spec.worldbody
    if floating_base:
        parent = parent.add_body(name=f"{prefix}{BASE_ANCHOR_LINK}", gravcomp=1.0)
        _inertial(parent, BASE_LINK_MASS, (0, 0, 0), 1e-6 * np.eye(3))
        for i, (name, limits) in enumerate(zip(BASE_JOINT_NAMES, BASE_JOINT_LIMITS, strict=True)):
            last = i == len(BASE_JOINT_NAMES) - 1
            body = parent.add_body(
                name=f"{prefix}{root.name}" if last else f"{prefix}{name.lower()}", gravcomp=1.0
            )
            prismatic = i < 3
            force = phys.base_force if prismatic else phys.base_torque
            body.add_joint(
                name=f"{prefix}{name}",
                axis=np.eye(3)[i % 3],
                range=list(limits),
                limited=True,
                type=mujoco.mjtJoint.mjJNT_SLIDE if prismatic else mujoco.mjtJoint.mjJNT_HINGE,
                damping=cfg.mujoco.motor_damping * force / BASE_SPEED,
            )
            _actuator(spec, f"{prefix}{name}", force / BASE_SATURATION[0 if prismatic else 1], force)
            if not last:
                _inertial(body, BASE_LINK_MASS, (0, 0, 0), 1e-6 * np.eye(3))
            parent = body
        forearm = parent
    else:
        forearm = parent.add_body(name=f"{prefix}{root.name}")
    bodies = {root.name: forearm}
    _link_geometry(forearm, cfg, side, root.mass, root.shapes, scale=1.0)
    for link in rest:
        body = bodies[link.parent].add_body(
            name=f"{prefix}{link.name}",
            pos=list(link.pos),
            quat=list(link.quat),
            gravcomp=float(floating_base),
        )
        scale = phys.finger_inertia_scale if link.name in FINGER_LINKS else 1.0
        _link_geometry(body, cfg, side, link.mass, link.shapes, scale)
        force = phys.wrist_force if link.joint.startswith("WR") else phys.finger_force
        body.add_joint(
            name=f"{prefix}{link.joint}",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=list(link.axis),
            range=list(link.limits),
            limited=True,
            damping=cfg.mujoco.motor_damping * force / phys.finger_max_speed,
            armature=0.0 if link.joint.startswith("WR") else cfg.mujoco.finger_armature,
        )
        if link.joint in COUPLED_JOINTS:
            spec.add_equality(
                type=mujoco.mjtEq.mjEQ_JOINT,
                name1=f"{prefix}{link.joint}",
                name2=f"{prefix}{COUPLED_JOINTS[link.joint]}",
                data=[0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
                solref=list(cfg.mujoco.contact_solref),
                solimp=[*cfg.mujoco.contact_solimp, 0.5, 2.0],
            )
        else:
            _actuator(spec, f"{prefix}{link.joint}", cfg.mujoco.position_kp, force)
        bodies[link.name] = body


def _link_geometry(body, cfg: EnvConfig, side: str, mass: float, shapes, scale: float) -> None:
    com, inertia = link_inertia(mass, shapes)
    _inertial(body, mass, com, scale * inertia)
    for shape in shapes:
        body.add_geom(
            type=_GEOM[shape.kind],
            size=[*shape.size, 0.0, 0.0][:3],
            pos=list(shape.pos),
            quat=list(shape.quat),
            rgba=HAND_RGBA,
            **_surface(cfg, side),
        )


def _actuator(spec: mujoco.MjSpec, joint: str, kp: float, force: float) -> None:
    act = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=kp)
    act.forcelimited = True
    act.forcerange = [-force, force]
    act.ctrllimited = False


def _mesh(spec: mujoco.MjSpec, name: str, mesh) -> str:
    spec.add_mesh(
        name=name,
        uservert=np.asarray(mesh.vertices, float).ravel().tolist(),
        userface=np.asarray(mesh.faces, int).ravel().tolist(),
    )
    return name


def _visual(body, mesh_name: str, rgba, pos=(0.0, 0.0, 0.0)) -> None:
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname=mesh_name,
        pos=list(pos),
        rgba=list(rgba),
        contype=0,
        conaffinity=0,
        group=1,
        density=0.0,
    )


def _add_bottle(spec: mujoco.MjSpec, cfg: EnvConfig, stage: int, bottle: Bottle) -> None:
    phys = cfg.physics
    body = spec.worldbody.add_body(name="bottle")
    if stage == 2:
        body.add_freejoint(name="bottle_free")
    _inertial(
        body,
        phys.bottle_mass,
        bottle.body.center_mass,
        np.diag(solid_cylinder_inertia(phys.bottle_mass, bottle.body_radius, bottle.body_height)),
    )
    _visual(body, _mesh(spec, "body_visual", bottle.body), bottle.body_rgba)
    surface = _surface(cfg, "object")
    if bottle.body_collision is None:
        hull = _mesh(spec, "body_hull", bottle.body.convex_hull)
        body.add_geom(name="body_hull", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=hull, group=3, **surface)
    else:
        for k, cyl in enumerate(bottle.body_collision):
            body.add_geom(
                name=f"body_{k}",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[cyl.radius, 0.5 * cyl.length, 0],
                pos=[0.0, 0.0, cyl.z_center],
                group=3,
                **surface,
            )
    joint_xyz = bottle.cap_joint_xyz
    r, h = bottle.cap_radius, bottle.cap_height
    cap = body.add_body(name="cap", pos=list(joint_xyz))
    _inertial(cap, phys.cap_mass, (0.0, 0.0, 0.5 * h), np.diag(solid_cylinder_inertia(phys.cap_mass, r, h)))
    cap.add_joint(
        name="cap_joint",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0, 0, 1],
        limited=False,
        frictionloss=phys.cap_joint_friction,
        solref_friction=list(cfg.mujoco.cap_friction_solref),
        solimp_friction=[*cfg.mujoco.cap_friction_solimp, 0.5, 2.0],
    )
    cap.add_geom(
        name="cap",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[r, 0.5 * h, 0],
        pos=[0.0, 0.0, 0.5 * h],
        group=3,
        **_cap_surface(cfg),
    )
    _visual(cap, _mesh(spec, "cap_visual", bottle.cap), CAP_RGBA, pos=-joint_xyz)
    for size, pos in (
        ([0.45 * r, 0.1 * r, 0.0004], [0.55 * r, 0.0, h]),
        ([0.0004, 0.1 * r, 0.45 * h], [r, 0.0, 0.5 * h]),
    ):
        cap.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=size,
            pos=pos,
            rgba=list(MARKER_RGBA),
            contype=0,
            conaffinity=0,
            group=1,
            density=0.0,
        )
