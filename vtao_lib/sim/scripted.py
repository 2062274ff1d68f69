"""A scripted bimanual motion: the left hand closes on the body while the right fingers twist the cap.

The right first and middle fingertips rest on the cap's far side. Each gait period they press (MCP
flexion, J2) while their abduction (J3) sweeps from +amplitude to -amplitude, then lift (J2 toward -0.6)
and sweep back. The left base moves toward the bottle and its fingers close. The gait turns the cap by
friction alone: it is the reference an honest learned twist is compared with, and the env's honesty checks
must count its rotation as explained.

Which stroke turns the cap depends on the contact model, so each backend has its own settings
(``GAITS``). Abduction toward +J3 carries the pads counter-clockwise (unscrewing). On PyBullet the
compliant cap holds the pads through the "lift", so the cap turns forward on the return stroke (J3 rising
while J2 extends) and the press stroke turns it little; on MuJoCo's stiff contacts the pads turn the cap
on the press stroke, so its gait sweeps the other way (negative amplitude), pressing lightly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vtao_lib.assets.hand_model import ACTUATED_JOINT_NAMES
from vtao_lib.config import EnvConfig

ACTION_DIM = 46
RIGHT = {name: k for k, name in enumerate(ACTUATED_JOINT_NAMES)}  # the first 20 action entries
LEFT = {name: 20 + k for k, name in enumerate(ACTUATED_JOINT_NAMES)}  # the next 20
LEFT_BASE_Y = 40 + 1  # -y is toward the bottle
PRESSING_FINGERS = ("FFJ2", "MFJ2")
SWEEPING_FINGERS = ("FFJ3", "MFJ3")
LEFT_CLOSING = ("FFJ2", "FFJ1", "MFJ2", "MFJ1", "RFJ2", "RFJ1", "LFJ2", "LFJ1")


GAIT_PERIOD_S = 0.4  # s, one press-sweep-lift-return cycle (PyBullet)


@dataclass(frozen=True)
class GaitSettings:
    """One backend's gait: cycle length (s), press (J2 action) and sweep amplitude (J3 action)."""

    period_s: float
    press: float
    amplitude: float


GAITS = {
    # honest on the seen bottles, 2 episodes each (results/benchmarks/gait_protocol_{backend}.json)
    "pybullet": GaitSettings(GAIT_PERIOD_S, press=1.0, amplitude=1.0),  # 12 of 20 (bottles 0-3, 6, 7)
    "mujoco": GaitSettings(0.6, press=0.3, amplitude=-0.3),  # 16 of 20 (all but bottles 5 and 9)
}


def gait_period(control_hz: int, period_s: float = GAIT_PERIOD_S) -> int:
    """Control steps of one gait cycle at a control rate."""
    return max(round(period_s * control_hz), 2)


def backend_gait(env_cfg: EnvConfig, steps: int, settings: GaitSettings | None = None) -> np.ndarray:
    """[steps, 46] actions of the twist gait with ``settings`` (default: those of the config's backend)."""
    gait = settings or GAITS[env_cfg.backend]
    period = gait_period(env_cfg.physics.control_hz, gait.period_s)
    return twist_gait(steps, period, press=gait.press, amplitude=gait.amplitude)


def twist_gait(
    steps: int, period: int, press: float = 1.0, amplitude: float = 1.0, approach: float = -0.8
) -> np.ndarray:
    """[steps, 46] actions of the gait, ``period`` control steps a cycle; every other component stays 0
    (the pre-grasp pose)."""
    return gait_rows(np.arange(steps), steps, period, press, amplitude, approach)


def gait_rows(
    t: np.ndarray,
    steps: int,
    period: int,
    press: float | np.ndarray = 1.0,
    amplitude: float | np.ndarray = 1.0,
    approach: float = -0.8,
) -> np.ndarray:
    """[n, 46] actions of the gait at control steps ``t`` [n] of a ``steps``-step episode; ``press`` and
    ``amplitude`` are scalars or one value per step [n]."""
    if period < 2:
        raise ValueError(f"period: expected at least 2 control steps, got {period}")
    phase = (t % period) / period  # [n] in [0, 1)
    forward = phase < 0.5
    sweep = np.where(forward, amplitude - 4 * amplitude * phase, -amplitude + 4 * amplitude * (phase - 0.5))
    actions = left_rows(t, steps, approach)
    actions[:, [RIGHT[j] for j in PRESSING_FINGERS]] = np.where(forward, press, -0.6)[:, None]
    actions[:, [RIGHT[j] for j in SWEEPING_FINGERS]] = sweep[:, None]
    return actions


def left_rows(t: np.ndarray, steps: int, approach: float = -0.8) -> np.ndarray:
    """[n, 46] actions at control steps ``t`` [n] with the left hand's part of the gait (its base moves
    ``approach`` toward the bottle and its fingers close, both over the first third of the episode) and
    every other component 0."""
    actions = np.zeros((len(t), ACTION_DIM))
    ramp = np.minimum((t + 1) / max(steps // 3, 1), 1.0)  # [n] 0 -> 1 over the first third
    actions[:, LEFT_BASE_Y] = approach * ramp
    actions[:, [LEFT[j] for j in LEFT_CLOSING]] = 0.6 * ramp[:, None]
    return actions
