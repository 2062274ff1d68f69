"""A scripted bimanual motion: the left hand closes on the body while the right fingers twist the cap.

The right first and middle fingertips rest on the cap's far side. Each gait period they press (MCP
flexion, J2) while their abduction (J3) sweeps from +amplitude to -amplitude, which carries the pads in
the unscrewing (counter-clockwise) direction, then lift off and sweep back. The left base moves toward the
bottle and its fingers close. The gait turns the cap by friction alone: it is the reference an honest
learned twist is compared with, and the env's honesty checks must count its rotation as explained.
"""

from __future__ import annotations

import numpy as np

from vtao_lib.assets.hand_model import ACTUATED_JOINT_NAMES

ACTION_DIM = 46
RIGHT = {name: k for k, name in enumerate(ACTUATED_JOINT_NAMES)}  # the first 20 action entries
LEFT = {name: 20 + k for k, name in enumerate(ACTUATED_JOINT_NAMES)}  # the next 20
LEFT_BASE_Y = 40 + 1  # -y is toward the bottle
PRESSING_FINGERS = ("FFJ2", "MFJ2")
SWEEPING_FINGERS = ("FFJ3", "MFJ3")
LEFT_CLOSING = ("FFJ2", "FFJ1", "MFJ2", "MFJ1", "RFJ2", "RFJ1", "LFJ2", "LFJ1")


GAIT_PERIOD_S = 0.4  # s, one press-sweep-lift-return cycle


def gait_period(control_hz: int) -> int:
    """Control steps of one gait cycle at a control rate."""
    return max(round(GAIT_PERIOD_S * control_hz), 2)


def twist_gait(
    steps: int, period: int, press: float = 1.0, amplitude: float = 1.0, approach: float = -0.8
) -> np.ndarray:
    """[steps, 46] actions of the gait, ``period`` control steps a cycle; every other component stays 0
    (the pre-grasp pose)."""
    if period < 2:
        raise ValueError(f"period: expected at least 2 control steps, got {period}")
    t = np.arange(steps)
    phase = (t % period) / period  # [steps] in [0, 1)
    forward = phase < 0.5
    sweep = np.where(forward, amplitude - 4 * amplitude * phase, -amplitude + 4 * amplitude * (phase - 0.5))
    actions = np.zeros((steps, ACTION_DIM))
    actions[:, [RIGHT[j] for j in PRESSING_FINGERS]] = np.where(forward, press, -0.6)[:, None]
    actions[:, [RIGHT[j] for j in SWEEPING_FINGERS]] = sweep[:, None]
    ramp = np.minimum((t + 1) / max(steps // 3, 1), 1.0)  # [steps] 0 -> 1 over the first third
    actions[:, LEFT_BASE_Y] = approach * ramp
    actions[:, [LEFT[j] for j in LEFT_CLOSING]] = 0.6 * ramp[:, None]
    return actions
