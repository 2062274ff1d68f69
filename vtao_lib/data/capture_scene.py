"""The ego-centric view of a human capture: table, bottle, and either skin-coloured capsule hands or the
retargeted robot hands, rendered with PyBullet's TinyRenderer (CPU, deterministic).

The table and the bottle look as in the RL task's scene (``vtao_lib.sim.pybullet.scene``), so that an encoder
pre-trained on these frames sees the same world in RL. Nothing here simulates physics: every pose comes from
the demonstrator (the "motion capture"), and bodies are placed kinematically.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from vtao_lib.assets.bottle_urdf import load_bottle_urdf, write_bottle_urdf
from vtao_lib.assets.bottles import Bottle
from vtao_lib.assets.hand_model import JOINT_NAMES
from vtao_lib.assets.hand_urdf import write_hand_urdf
from vtao_lib.sim.backend import TABLE_HALF_EXTENTS
from vtao_lib.sim.camera import FAR, NEAR
from vtao_lib.sim.pybullet.hand import joint_info_index
from vtao_lib.sim.pybullet.render import render_rgb

SKIN_RGBA = (0.88, 0.68, 0.56, 1.0)
TABLE_RGBA = (0.55, 0.45, 0.35, 1.0)  # as in the RL scene


def intrinsics(width: int, height: int, vertical_fov_deg: float) -> np.ndarray:
    """(3, 3) pinhole matrix K of a camera with square pixels and the principal point at the centre."""
    fy = 0.5 * height / np.tan(np.radians(vertical_fov_deg) / 2.0)
    return np.array([[fy, 0.0, width / 2.0], [0.0, fy, height / 2.0], [0.0, 0.0, 1.0]])


def vertical_fov_deg(K: np.ndarray, height: int) -> float:
    """Vertical field of view of K for an image of the given height."""
    return float(np.degrees(2.0 * np.arctan(0.5 * height / K[1, 1])))


def _rotation_to_quat(rot: np.ndarray) -> list[float]:
    """(3, 3) rotation -> PyBullet quaternion [x, y, z, w]."""
    return Rotation.from_matrix(rot).as_quat().tolist()


def _segment_rotation(direction: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose z axis is the unit vector ``direction``."""
    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=1)


class CaptureScene:
    """A PyBullet DIRECT client holding one bottle and two hands, posed per frame and rendered."""

    def __init__(self, bottle: Bottle, width: int, height: int, K: np.ndarray, hands: str):
        if hands not in ("human", "robot"):
            raise ValueError(f"render_hands: expected 'human' or 'robot', got {hands!r}")
        self.width, self.height, self.hands = width, height, hands
        self.fov = vertical_fov_deg(K, height)
        self.client = p.connect(p.DIRECT)
        self._tmp = tempfile.TemporaryDirectory(prefix="vtao_capture_")
        c = self.client
        vis = p.createVisualShape(
            p.GEOM_BOX, halfExtents=TABLE_HALF_EXTENTS, rgbaColor=TABLE_RGBA, physicsClientId=c
        )
        p.createMultiBody(0, -1, vis, basePosition=[0, 0, -TABLE_HALF_EXTENTS[2]], physicsClientId=c)
        urdf = write_bottle_urdf(bottle, Path(self._tmp.name) / "bottle")
        self.bottle_id = load_bottle_urdf(urdf, fixed_base=True, client=c)
        self._bottle_com = np.asarray(p.getDynamicsInfo(self.bottle_id, -1, physicsClientId=c)[3])
        self._capsules: list[list[int]] = [[], []]  # per hand: capsule body ids
        self._capsule_lengths: list[np.ndarray] = [np.zeros(0), np.zeros(0)]
        self._robot: list[int] = []
        if hands == "robot":
            for side in ("right", "left"):
                path = write_hand_urdf(side, Path(self._tmp.name) / f"{side}.urdf", floating_base=False)
                self._robot.append(p.loadURDF(str(path), useFixedBase=True, physicsClientId=c))
            self._robot_joints = [self._joint_indices(body) for body in self._robot]
            self._robot_com = [
                np.asarray(p.getDynamicsInfo(body, -1, physicsClientId=c)[3]) for body in self._robot
            ]

    def _joint_indices(self, body: int) -> list[int]:
        """PyBullet joint index of each of the 24 JOINT_NAMES."""
        names = {
            name[3:] if name[2] == "_" else name: j
            for name, j in joint_info_index(body, self.client, 1).items()
        }  # without the side prefix
        return [names[n] for n in JOINT_NAMES]

    def set_capsule_hands(self, lengths: list[np.ndarray], radii: np.ndarray) -> None:
        """Create the capsules of both human hands: lengths [2][S] m (constant for a person), radii (S,)."""
        c = self.client
        for hand in range(2):
            for body in self._capsules[hand]:
                p.removeBody(body, physicsClientId=c)
            bodies = []
            for length, radius in zip(lengths[hand], radii, strict=True):
                vis = p.createVisualShape(
                    p.GEOM_CAPSULE, radius=float(radius), length=float(max(length, 1e-4)),
                    rgbaColor=SKIN_RGBA, physicsClientId=c,
                )  # fmt: skip
                bodies.append(p.createMultiBody(0, -1, vis, basePosition=[0, 0, -5], physicsClientId=c))
            self._capsules[hand] = bodies
            self._capsule_lengths[hand] = np.asarray(lengths[hand])

    def pose_capsules(self, segments: np.ndarray) -> None:
        """segments: (2, S, 2, 3) world end points of each hand's capsules."""
        for hand in range(2):
            for body, (a, b) in zip(self._capsules[hand], segments[hand], strict=True):
                rot = _segment_rotation(b - a)
                p.resetBasePositionAndOrientation(
                    body, (0.5 * (a + b)).tolist(), _rotation_to_quat(rot), physicsClientId=self.client
                )

    def pose_robot_hands(self, forearm_frames: np.ndarray, joint_pos: np.ndarray) -> None:
        """forearm_frames: (2, 4, 4) world frames of the right and left forearm; joint_pos: (2, 24) rad."""
        for body, joints, com, frame, q in zip(
            self._robot, self._robot_joints, self._robot_com, forearm_frames, joint_pos, strict=True
        ):
            rot, pos = frame[:3, :3], frame[:3, 3]
            p.resetBasePositionAndOrientation(
                body, (pos + rot @ com).tolist(), _rotation_to_quat(rot), physicsClientId=self.client
            )
            for j, angle in zip(joints, q, strict=True):
                p.resetJointState(body, j, float(angle), physicsClientId=self.client)

    def pose_bottle(self, bottle_frame: np.ndarray, cap_angle: float) -> None:
        """bottle_frame: (4, 4) world frame of the bottle; cap_angle: rad about its axis."""
        rot, pos = bottle_frame[:3, :3], bottle_frame[:3, 3]
        p.resetBasePositionAndOrientation(
            self.bottle_id, (pos + rot @ self._bottle_com).tolist(), _rotation_to_quat(rot),
            physicsClientId=self.client,
        )  # fmt: skip
        p.resetJointState(self.bottle_id, 0, float(cap_angle), physicsClientId=self.client)

    def render(self, camera_frame: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 image seen from camera_frame (4, 4): world pose, OpenCV axes (x right, y down)."""
        rot, eye = camera_frame[:3, :3], camera_frame[:3, 3]
        view = p.computeViewMatrix(eye.tolist(), (eye + rot[:, 2]).tolist(), (-rot[:, 1]).tolist())
        proj = p.computeProjectionMatrixFOV(self.fov, self.width / self.height, NEAR, FAR)
        return render_rgb(self.width, self.height, view, proj, self.client)

    def close(self) -> None:
        if p.isConnected(self.client):
            p.disconnect(self.client)
        self._tmp.cleanup()
