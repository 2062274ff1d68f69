"""The physics seam: what the task asks of a simulator, and the backend a config selects.

``env.py`` talks to the physics only through a :class:`TaskScene`. Each backend (``sim/pybullet/``,
``sim/mujoco/``) builds the same table, bottles and two Shadow hands from the same parameter tables
(``assets/``) and implements the scene; everything above it (rewards, honesty, tactile threshold, targets,
pre-grasp) is engine-free. Conventions at the seam: SI units, world frame (z up, bottle bottom centre at the
origin), quaternions as (x, y, z, w) (scipy's order), joint vectors in ``hand_model.JOINT_NAMES`` order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from vtao_lib.assets.bottles import Bottle
from vtao_lib.sim.hand_geometry import fingertips_local
from vtao_lib.sim.honesty import HonestyTracker
from vtao_lib.sim.pregrasp import left_pregrasp, right_pregrasp

if TYPE_CHECKING:
    from vtao_lib.config import EnvConfig
    from vtao_lib.sim.camera import HeadCamera

BACKENDS = ("pybullet", "mujoco")
TABLE_HALF_EXTENTS = (0.4, 0.4, 0.02)  # m; the table's top is z = 0


class HandView(Protocol):
    """One hand's readouts and commands."""

    home: np.ndarray  # [24] rad, the pre-grasp pose the actions are centred on
    targets: np.ndarray  # [24] rad, the joint targets the motors hold

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles [24] (rad) and velocities [24] (rad/s)."""

    def base_state(self) -> np.ndarray:
        """Left base joint values [6] (m, rad)."""

    def tactile_forces(self) -> np.ndarray:
        """[20] summed normal force (N) on each tactile sensor's links from other bodies."""

    def palm_centre(self) -> np.ndarray:
        """[3] world position of the palm surface centre."""

    def root_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """World position [3] and rotation [3, 3] of the hand's root frame."""


class TaskScene(Protocol):
    """One bottle-cap scene: build per bottle, reset, command, step with measurements, query, render."""

    right: HandView
    left: HandView
    bottle: Bottle
    bottle_index: int | None
    cap_angle: float  # rad, cumulative rotation of the cap relative to the body this episode
    initial_bottle_pos: np.ndarray
    initial_bottle_orn: np.ndarray
    initial_left_palm: np.ndarray

    def load_bottle(self, index: int) -> None: ...
    def reset(self, rng: np.random.Generator) -> None: ...
    def apply_action(self, action: np.ndarray) -> None: ...
    def step(self) -> StepMeasurement: ...
    def step_physics(self, substeps: int) -> None:
        """Bare physics substeps without measurements (benchmarks compare the env against this)."""

    def bottle_pose(self) -> tuple[np.ndarray, np.ndarray]: ...
    def left_links_on_body(self) -> int: ...
    def cap_axis(self) -> np.ndarray: ...
    def cap_top_z(self) -> float: ...
    def right_fingertips(self, q_right: np.ndarray) -> np.ndarray: ...
    def render(self, camera: HeadCamera, size: int) -> np.ndarray: ...
    def drawing_client(self) -> int:
        """A PyBullet client showing the current state, for figures drawn with PyBullet's renderer."""

    def close(self) -> None: ...


@dataclass
class StepMeasurement:
    """What one control step measured (world frame, SI units)."""

    d_theta: float  # rad the cap turned relative to the body
    c_flag: bool  # the right hand touched the cap in some substep
    tracker: HonestyTracker  # this step's substeps only


class SceneBase:
    """What every backend's scene shares: its settings, and the queries derived the same way from the bottle
    frame and the right hand's root frame."""

    bottle: Bottle
    right: HandView

    def __init__(self, cfg: EnvConfig, stage: int, bottles: list[Bottle]):
        if stage not in (1, 2):
            raise ValueError(f"stage: expected 1 (bottle fixed) or 2 (bottle free), got {stage!r}")
        self.cfg, self.phys, self.stage, self.bottles = cfg, cfg.physics, stage, bottles
        self._right_pregrasp: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._left_pregrasp: dict[int, tuple[np.ndarray, np.ndarray | None]] = {}

    def _solve_pregrasps(self, index: int) -> None:
        """Solve (once) both pre-grasps of bottle ``index`` (``env.right_pregrasp``, ``left_pregrasp``)."""
        if index not in self._right_pregrasp:
            bottle = self.bottles[index]
            self._right_pregrasp[index] = right_pregrasp(bottle, self.cfg.right_pregrasp)
            self._left_pregrasp[index] = left_pregrasp(bottle, self.cfg.left_pregrasp)

    def bottle_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """Bottle frame origin [3] (bottom centre, m) and rotation [3, 3] (world)."""
        raise NotImplementedError

    def right_home(self) -> tuple[np.ndarray, np.ndarray]:
        """The right pre-grasp of the current bottle: joint angles [24] and forearm position [3] (world)."""
        return self._right_pregrasp[self.bottle_index]

    def left_home(self) -> tuple[np.ndarray, np.ndarray | None]:
        """The left pre-grasp of the current bottle: joint angles [24] and forearm position [3] (world; None
        for the palm pre-grasp, which each scene anchors by its palm)."""
        return self._left_pregrasp[self.bottle_index]

    def cap_axis(self) -> np.ndarray:
        """World direction of the cap joint axis (the bottle's +z)."""
        return self.bottle_frame()[1][:, 2]

    def cap_axis_point(self) -> np.ndarray:
        """A world point on the cap joint axis (the centre of the cap's bottom face)."""
        pos, rot = self.bottle_frame()
        return pos + rot @ self.bottle.cap_joint_xyz

    def cap_top_z(self) -> float:
        """World height of the cap's top face centre."""
        return float(self.cap_axis_point()[2] + self.cap_axis()[2] * self.bottle.cap_height)

    def right_fingertips(self, q_right: np.ndarray) -> np.ndarray:
        """[5, 3] world fingertip points of the right hand at joint angles q_right [24]."""
        pos, rot = self.right.root_frame()
        return pos + fingertips_local(q_right, "right") @ rot.T


def make_scene(cfg: EnvConfig, stage: int, bottles: list[Bottle]) -> TaskScene:
    """The scene of ``cfg.backend``."""
    if cfg.backend == "pybullet":
        from vtao_lib.sim.pybullet.scene import BottleCapScene

        return BottleCapScene(cfg, stage, bottles)
    if cfg.backend == "mujoco":
        from vtao_lib.sim.mujoco.scene import MujocoScene

        return MujocoScene(cfg, stage, bottles)
    raise ValueError(f"env.backend: expected one of {list(BACKENDS)}, got {cfg.backend!r}")
