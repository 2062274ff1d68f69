"""The shared renderer: PyBullet's TinyRenderer drawing another engine's state, the picture every backend
and the dataset's capture share (the pre-trained encoders saw it).

A physics-free PyBullet copy of the task with the same hands and bottles as the PyBullet backend
(``pybullet/scene.py``), never stepped: before each frame the hands' joints, roots and base and the bottle's
pose and cap angle are copied from the drawn scene. The MuJoCo backend draws with it under
``env.mujoco.renderer: tinyrenderer`` (docs/backends.md has both timings).
"""

from __future__ import annotations

import numpy as np

from vtao_lib.assets.bottles import Bottle
from vtao_lib.config import EnvConfig
from vtao_lib.sim.camera import HeadCamera
from vtao_lib.sim.pybullet.scene import BottleCapScene


class TinyRendererMirror:
    """Renders a MuJoCo scene's current state with TinyRenderer."""

    def __init__(self, cfg: EnvConfig, stage: int, bottles: list[Bottle]):
        self.copy = BottleCapScene(cfg, stage, bottles)

    def render(self, scene, camera: HeadCamera, size: int) -> np.ndarray:
        """[size, size, 3] uint8 RGB of ``scene`` (a MujocoScene) from ``camera``."""
        return self.pose(scene).render(camera, size)

    def pose(self, scene) -> BottleCapScene:
        """The PyBullet copy, posed as ``scene`` (a MujocoScene) is now."""
        copy = self.copy
        copy.load_bottle(scene.bottle_index)
        for source, target in ((scene.right, copy.right), (scene.left, copy.left)):
            q, _ = source.joint_state()
            target.reset_joints(q, source.home)
        copy.left.reset_base(scene.left.base_state())
        for source, target in ((scene.right, copy.right), (scene.left, copy.left)):
            target.set_root_pose(*source.root_frame())
        position, rotation = scene.bottle_frame()
        copy.pose_bottle(position, rotation, scene.cap_angle)
        return copy

    def close(self) -> None:
        self.copy.close()
