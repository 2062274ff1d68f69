"""The ego-centric head camera: behind and above the hands, looking down at the bottle.

The camera frame follows the OpenCV convention (x right, y down, z forward), the frame in which the paper
expresses the object state O. Each backend renders it (``scene.render(camera, size)``) with the same pose
and intrinsics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

EYE = np.array([-0.30, -0.10, 0.45])  # m, world; a seated person's head behind the table
TARGET = np.array([0.0, 0.02, 0.14])  # m, world; the cap and the fingers around it
UP = np.array([0.0, 0.0, 1.0])
FOV_DEG = 55.0
NEAR, FAR = 0.05, 2.0


@dataclass(frozen=True)
class HeadCamera:
    """A pinhole camera with a world pose and a vertical field of view; square images."""

    eye: np.ndarray = field(default_factory=EYE.copy)
    target: np.ndarray = field(default_factory=TARGET.copy)
    up: np.ndarray = field(default_factory=UP.copy)
    fov_deg: float = FOV_DEG

    def rotation(self) -> np.ndarray:
        """[3, 3] camera-to-world rotation; columns are the camera's x (right), y (down), z (forward).
        Computed once (the pose is frozen) and read-only; the env reads it every control step."""
        return self._rotation

    @cached_property
    def _rotation(self) -> np.ndarray:
        forward = (self.target - self.eye) / np.linalg.norm(self.target - self.eye)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        rotation = np.stack([right, down, forward], axis=1)
        rotation.flags.writeable = False
        return rotation

    def world_to_camera(self, points: np.ndarray) -> np.ndarray:
        """points: [..., 3] world -> [..., 3] camera frame."""
        return (points - self.eye) @ self.rotation()
