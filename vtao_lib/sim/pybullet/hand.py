"""One Shadow hand in a PyBullet scene: joint bookkeeping, rate-limited position motors, readouts.

The hand's actions are absolute joint targets around its pre-grasp ``home`` (``sim/targets.py``); the
left hand's 6-DoF base works the same way around ``base_home``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from vtao_lib.assets.hand_model import (
    BASE_JOINT_NAMES,
    JOINT_NAMES,
    LINK_NAMES,
    SIDE_PREFIX,
    TACTILE_SENSORS,
)
from vtao_lib.sim.hand_geometry import FINGER_LINKS, PALM_CENTRE_LOCAL, fingertips_local
from vtao_lib.sim.targets import next_base_targets, next_joint_targets

if TYPE_CHECKING:
    from vtao_lib.sim.pybullet.scene import BottleCapScene


def joint_info_index(body: int, client: int, field: int) -> dict[str, int]:
    """{name: joint index} of a body's joints, the name being ``getJointInfo`` field ``field`` (1: the
    joint's name, 12: its child link's)."""
    return {
        p.getJointInfo(body, j, physicsClientId=client)[field].decode(): j
        for j in range(p.getNumJoints(body, physicsClientId=client))
    }


class Hand:
    """Joint bookkeeping and motors of one hand in a scene."""

    def __init__(self, body: int, side: str, scene: BottleCapScene):
        self.body, self.side, self.scene, self.client = body, side, scene, scene.client
        prefix = SIDE_PREFIX[side]
        index = joint_info_index(body, self.client, 1)
        links = joint_info_index(body, self.client, 12)
        self.joints = np.array([index[prefix + n] for n in JOINT_NAMES])  # [24] PyBullet joint indices
        self.joint_list = self.joints.tolist()
        floating = (prefix + BASE_JOINT_NAMES[0]) in index
        self.base_joints = np.array([index[prefix + n] for n in BASE_JOINT_NAMES] if floating else [], int)
        self.palm_link = links[prefix + "palm"]
        root = p.getBodyInfo(body, physicsClientId=self.client)[0].decode().removeprefix(prefix)
        named = {-1: root} | {
            j: name.removeprefix(prefix) for name, j in links.items()
        }  # PyBullet link -> name
        self.link_index = {
            j: LINK_NAMES.index(n) for j, n in named.items() if n in LINK_NAMES
        }  # -> LINK_NAMES
        self.link_label = {j: f"{side} {name}" for j, name in named.items()}  # physics_bounds' names
        self.sensor_of_link = {
            links[prefix + link]: s for s, (_, names) in enumerate(TACTILE_SENSORS) for link in names
        }
        self.targets = np.zeros(len(JOINT_NAMES))
        self.home = np.zeros(len(JOINT_NAMES))
        self.base_targets = np.zeros(len(BASE_JOINT_NAMES))
        self.base_home = np.zeros(len(BASE_JOINT_NAMES))
        self._configure_dynamics(links, prefix)
        masses = [p.getDynamicsInfo(body, j, physicsClientId=self.client)[0] for j in links.values()]
        self.weight = 9.81 * float(sum(masses))  # N, every link below the root

    def _configure_dynamics(self, links: dict[str, int], prefix: str) -> None:
        """Friction on every link; finger links get ``finger_inertia_scale`` times their inertia."""
        phys, c = self.scene.phys, self.client
        for name, link in links.items():
            p.changeDynamics(self.body, link, lateralFriction=phys.lateral_friction, physicsClientId=c)
            if name.removeprefix(prefix) in FINGER_LINKS:
                inertia = p.getDynamicsInfo(self.body, link, physicsClientId=c)[2]
                scaled = [phys.finger_inertia_scale * i for i in inertia]
                p.changeDynamics(self.body, link, localInertiaDiagonal=scaled, physicsClientId=c)

    # poses
    def reset_joints(self, q: np.ndarray, home: np.ndarray) -> None:
        """q: [24] hand joint angles, targets follow; home: [24] the pre-grasp the actions are centred on."""
        self.home = home.copy()
        for j, angle in zip(self.joints, q, strict=True):
            p.resetJointState(self.body, int(j), float(angle), 0.0, physicsClientId=self.client)
        self.targets = q.copy()
        self._send_joint_targets()

    def reset_base(self, base: np.ndarray) -> None:
        """base: [6] left base joint values (m, rad); they become the home of the base actions."""
        for j, value in zip(self.base_joints, base, strict=True):
            p.resetJointState(self.body, int(j), float(value), 0.0, physicsClientId=self.client)
        self.base_home = base.copy()
        self.base_targets = base.copy()
        self._send_base_targets()

    def set_root_pose(self, position: np.ndarray, rotation: np.ndarray) -> None:
        """Place the fixed root link frame (forearm, or base anchor) at a world pose."""
        quat = _matrix_to_quaternion(rotation)
        # PyBullet places the base centre of mass; shift by the root's inertial offset.
        com_local = np.asarray(p.getDynamicsInfo(self.body, -1, physicsClientId=self.client)[3])
        p.resetBasePositionAndOrientation(
            self.body, (position + rotation @ com_local).tolist(), quat, physicsClientId=self.client
        )

    # control
    def command(self, joint_action: np.ndarray, base_action: np.ndarray | None = None) -> None:
        """joint_action: [20] in [-1, 1] mapped onto the joint ranges; base_action: [6] around home."""
        phys = self.scene.phys
        self.targets = next_joint_targets(self.targets, self.home, joint_action, phys)
        self._send_joint_targets()
        if base_action is not None:
            self.base_targets = next_base_targets(self.base_targets, self.base_home, base_action, phys)
            self._send_base_targets()

    def _send_joint_targets(self) -> None:
        phys, c = self.scene.phys, self.client
        for k, j in enumerate(self.joints):
            force = phys.wrist_force if k < 2 else phys.finger_force
            p.setJointMotorControl2(
                self.body, int(j), p.POSITION_CONTROL, targetPosition=float(self.targets[k]), force=force,
                positionGain=phys.position_gain, maxVelocity=phys.finger_max_speed, physicsClientId=c,
            )  # fmt: skip

    def _send_base_targets(self) -> None:
        phys, c = self.scene.phys, self.client
        # Each prismatic joint also carries its share of the hand's weight (its axis's vertical part), so
        # that base_force is what the arm pushes with.
        _, rot = self.root_frame()
        vertical = np.abs(rot[2, :3])  # [3] |world z component| of the anchor's x, y, z axes
        forces = [*(phys.base_force + self.weight * vertical), *([phys.base_torque] * 3)]
        for j, target, force in zip(self.base_joints, self.base_targets, forces, strict=True):
            p.setJointMotorControl2(
                self.body, int(j), p.POSITION_CONTROL, targetPosition=float(target), force=float(force),
                positionGain=phys.position_gain, physicsClientId=c,
            )  # fmt: skip

    # readouts
    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles [24] (rad) and velocities [24] (rad/s) in JOINT_NAMES order."""
        states = p.getJointStates(self.body, self.joints.tolist(), physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def base_state(self) -> np.ndarray:
        """Left base joint values [6] (m, rad)."""
        states = p.getJointStates(self.body, self.base_joints.tolist(), physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def tactile_forces(self) -> np.ndarray:
        """[20] summed normal force (N) on each sensor's links from contacts with other bodies."""
        forces = np.zeros(len(TACTILE_SENSORS))
        for contact in p.getContactPoints(bodyA=self.body, physicsClientId=self.client):
            if contact[2] == self.body:
                continue
            sensor = self.sensor_of_link.get(contact[3])
            if sensor is not None:
                forces[sensor] += contact[9]
        return forces

    def palm_centre(self) -> np.ndarray:
        """World position of the palm surface centre."""
        state = p.getLinkState(
            self.body, self.palm_link, computeForwardKinematics=1, physicsClientId=self.client
        )
        rot = np.asarray(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        return np.asarray(state[4]) + rot @ PALM_CENTRE_LOCAL

    def root_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """World position [3] and rotation [3, 3] of the root link frame."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        com_local = np.asarray(p.getDynamicsInfo(self.body, -1, physicsClientId=self.client)[3])
        rot = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return np.asarray(pos) - rot @ com_local, rot

    def fingertips_local(self, q: np.ndarray) -> np.ndarray:
        """[5, 3] fingertip points (thumb, ff, mf, rf, lf) in the forearm frame for joint angles q [24]."""
        return fingertips_local(q, self.side)

    def palm_centre_local(self) -> np.ndarray:
        """[3] palm surface centre in the root frame at the current joint angles."""
        pos, rot = self.root_frame()
        return (self.palm_centre() - pos) @ rot


def _matrix_to_quaternion(rot: np.ndarray) -> list[float]:
    """3x3 rotation matrix -> PyBullet quaternion (x, y, z, w)."""
    return Rotation.from_matrix(rot).as_quat().tolist()
