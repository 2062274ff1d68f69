"""The scene of the backend a config selects (``sim/backend.py`` defines what a scene is)."""

from __future__ import annotations

from vtao_lib.assets.bottles import Bottle
from vtao_lib.config import EnvConfig
from vtao_lib.sim.backend import BACKENDS, TaskScene


def make_scene(cfg: EnvConfig, stage: int, bottles: list[Bottle]) -> TaskScene:
    """The scene of ``cfg.backend``."""
    if cfg.backend == "pybullet":
        from vtao_lib.sim.pybullet.scene import BottleCapScene

        return BottleCapScene(cfg, stage, bottles)
    if cfg.backend == "mujoco":
        from vtao_lib.sim.mujoco.scene import MujocoScene

        return MujocoScene(cfg, stage, bottles)
    raise ValueError(f"env.backend: expected one of {list(BACKENDS)}, got {cfg.backend!r}")
