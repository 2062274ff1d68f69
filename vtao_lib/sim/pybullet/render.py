"""PyBullet's TinyRenderer (CPU, deterministic): the head camera's picture and any view and projection."""

from __future__ import annotations

import numpy as np
import pybullet as p

from vtao_lib.sim.camera import FAR, NEAR, HeadCamera


def render_camera(camera: HeadCamera, size: int, client: int) -> np.ndarray:
    """[size, size, 3] uint8 RGB image of the head camera."""
    if size < 16:
        raise ValueError(f"image_size: expected at least 16 px, got {size}")
    view = p.computeViewMatrix(camera.eye.tolist(), camera.target.tolist(), camera.up.tolist())
    proj = p.computeProjectionMatrixFOV(camera.fov_deg, 1.0, NEAR, FAR)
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
