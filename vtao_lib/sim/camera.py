"""The ego-centric head camera: behind and above the hands, looking down at the bottle.

The camera frame follows the OpenCV convention (x right, y down, z forward), the frame in which the paper
expresses the object state O. Rendering uses PyBullet's TinyRenderer (CPU, deterministic).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

EYE = np.array([-0.30, -0.10, 0.45])  # m, world; a seated person's head behind the table
TARGET = np.array([0.0, 0.02, 0.14])  # m, world; the cap and the fingers around it
UP = np.array([0.0, 0.0, 1.0])
FOV_DEG = 55.0
NEAR, FAR = 0.05, 2.0


@dataclass(frozen=True)
class HeadCamera:
    """A pinhole camera with a world pose; renders square RGB images."""

    eye: np.ndarray = field(default_factory=EYE.copy)
    target: np.ndarray = field(default_factory=TARGET.copy)
    up: np.ndarray = field(default_factory=UP.copy)
    fov_deg: float = FOV_DEG

    def rotation(self) -> np.ndarray:
        """[3, 3] camera-to-world rotation; columns are the camera's x (right), y (down), z (forward)."""
        forward = (self.target - self.eye) / np.linalg.norm(self.target - self.eye)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        return np.stack([right, down, forward], axis=1)

    def world_to_camera(self, points: np.ndarray) -> np.ndarray:
        """points: [..., 3] world -> [..., 3] camera frame."""
        return (points - self.eye) @ self.rotation()

    def render(self, size: int, client: int) -> np.ndarray:
        """[size, size, 3] uint8 RGB image."""
        if size < 16:
            raise ValueError(f"image_size: expected at least 16 px, got {size}")
        view = p.computeViewMatrix(self.eye.tolist(), self.target.tolist(), self.up.tolist())
        proj = p.computeProjectionMatrixFOV(self.fov_deg, 1.0, NEAR, FAR)
        return render_rgb(size, size, view, proj, client)


def render_rgb(width: int, height: int, view: list, proj: list, client: int) -> np.ndarray:
    """[height, width, 3] uint8 RGB image of a view and projection matrix (TinyRenderer, no shadows)."""
    _, _, rgba, _, _ = p.getCameraImage(
        width,
        height,
        view,
        proj,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
        shadow=0,
        physicsClientId=client,
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
