"""Rate-limited absolute joint targets, the same on every backend.

Each of a hand's 20 action components maps [-1, 1] onto its joint's pre-grasp angle +-
``finger_action_window`` (clipped to the joint limits); the held targets move toward the commanded ones by
at most ``target_rate_limit`` per control step, and the coupled distal joints (J0) take their J1 target. The
left hand's 6 base components map onto ``base_home`` +- (``base_reach`` x 3, ``base_turn`` x 3), moving at
most ``base_rate_limit`` per step.
"""

from __future__ import annotations

import numpy as np

from vtao_lib.assets.hand_model import ACTUATED_JOINT_NAMES, COUPLED_JOINTS, JOINT_LIMITS, JOINT_NAMES
from vtao_lib.config import PhysicsConfig

ACTUATED = np.array([JOINT_NAMES.index(n) for n in ACTUATED_JOINT_NAMES])  # [20] into JOINT_NAMES
COUPLED = np.array([[JOINT_NAMES.index(j0), JOINT_NAMES.index(j1)] for j0, j1 in COUPLED_JOINTS.items()])


def next_joint_targets(
    targets: np.ndarray, home: np.ndarray, action: np.ndarray, phys: PhysicsConfig
) -> np.ndarray:
    """targets, home: [24] rad; action: [20] in [-1, 1] -> the next held targets [24].

    ``absolute``: toward home + action x window at most ``target_rate_limit`` a step; ``relative``: the held
    target plus action x ``relative_target_scale``; both kept within home +- window and the joint limits.
    """
    window = phys.finger_action_window
    lo = np.maximum(JOINT_LIMITS[ACTUATED, 0], home[ACTUATED] - window)  # [20]
    hi = np.minimum(JOINT_LIMITS[ACTUATED, 1], home[ACTUATED] + window)
    current, action = targets[ACTUATED], np.clip(action, -1, 1)
    if phys.target_mode == "relative":
        moved = current + action * phys.relative_target_scale
    else:
        desired = np.clip(home[ACTUATED] + action * window, lo, hi)
        moved = current + np.clip(desired - current, -phys.target_rate_limit, phys.target_rate_limit)
    out = targets.copy()
    out[ACTUATED] = np.clip(moved, lo, hi)
    out[COUPLED[:, 0]] = out[COUPLED[:, 1]]
    return out


def next_base_targets(
    targets: np.ndarray, home: np.ndarray, action: np.ndarray, phys: PhysicsConfig
) -> np.ndarray:
    """targets, home: [6] m and rad; action: [6] in [-1, 1] -> the next held base targets [6] (absolute:
    toward home + action x span at most ``base_rate_limit`` a step; relative: plus action x that limit)."""
    span = np.array([phys.base_reach] * 3 + [phys.base_turn] * 3)
    action = np.clip(action, -1, 1)
    if phys.target_mode == "relative":
        moved = targets + action * phys.base_rate_limit
    else:
        moved = targets + np.clip(home + action * span - targets, -phys.base_rate_limit, phys.base_rate_limit)
    return np.clip(moved, home - span, home + span)


def smoothed_action(previous: np.ndarray, action: np.ndarray, ema: float) -> np.ndarray:
    """The action the targets follow: the exponential moving average ema x previous + (1 - ema) x action
    (``action_ema`` 0: the action itself; Twisting Lids: 0.75)."""
    return ema * previous + (1.0 - ema) * np.clip(action, -1, 1)
