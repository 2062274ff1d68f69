"""Rate-limited targets, relative targets and the action average, against values worked out by hand."""

import dataclasses

import numpy as np
import pytest

from vtao_lib.assets.hand_model import JOINT_LIMITS, JOINT_NAMES
from vtao_lib.config import load_config
from vtao_lib.sim.targets import ACTUATED, next_base_targets, next_joint_targets, smoothed_action

FFJ2, FFJ1, FFJ0 = (JOINT_NAMES.index(n) for n in ("FFJ2", "FFJ1", "FFJ0"))
A_FFJ2, A_FFJ1 = (list(ACTUATED).index(j) for j in (FFJ2, FFJ1))  # their places in the 20-d action


def _phys(**changes):
    return dataclasses.replace(load_config().env.physics, **changes)  # window 0.6, rate 0.3, scale 0.1


def _home() -> np.ndarray:
    return np.clip(np.full(24, 0.5), JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])


def test_absolute_targets_approach_home_plus_window_at_the_rate_limit():
    home, action = _home(), np.zeros(20)
    action[A_FFJ2] = 1.0  # desired FFJ2: 0.5 + 0.6 = 1.1 rad
    first = next_joint_targets(home, home, action, _phys())
    assert first[FFJ2] == pytest.approx(0.8)  # 0.5 + the 0.3 rad rate limit
    second = next_joint_targets(first, home, action, _phys())
    assert second[FFJ2] == pytest.approx(1.1)  # reached
    assert next_joint_targets(second, home, action, _phys())[FFJ2] == pytest.approx(1.1)


def test_relative_targets_move_by_the_scale_and_stop_at_the_window():
    phys, home, action = _phys(target_mode="relative"), _home(), np.zeros(20)
    action[A_FFJ1], action[A_FFJ2] = 0.5, -1.0
    targets = home.copy()
    for _ in range(3):
        targets = next_joint_targets(targets, home, action, phys)
    assert targets[FFJ1] == pytest.approx(0.5 + 3 * 0.05)  # 0.5 x 0.1 rad a step
    assert targets[FFJ0] == targets[FFJ1]  # the coupled distal joint follows J1
    assert targets[FFJ2] == pytest.approx(0.2)  # 0.5 - 3 x 0.1
    for _ in range(10):
        targets = next_joint_targets(targets, home, action, phys)
    assert targets[FFJ2] == pytest.approx(max(JOINT_LIMITS[FFJ2, 0], 0.5 - 0.6))  # window or joint limit


def test_relative_base_targets_move_by_the_base_rate_and_stay_within_the_span():
    phys, home = _phys(target_mode="relative"), np.zeros(6)
    action = np.array([1.0, -0.5, 0.0, 0.0, 0.0, 1.0])
    targets = next_base_targets(home, home, action, phys)
    np.testing.assert_allclose(targets, [0.02, -0.01, 0, 0, 0, 0.02])  # x base_rate_limit 0.02
    for _ in range(50):
        targets = next_base_targets(targets, home, action, phys)
    np.testing.assert_allclose(targets, [0.08, -0.08, 0, 0, 0, 0.4])  # base_reach 0.08, base_turn 0.4


def test_action_average_by_hand():
    a1, a2 = np.array([1.0, -1.0]), np.array([0.0, 1.0])
    first = smoothed_action(np.zeros(2), a1, 0.75)
    np.testing.assert_allclose(first, [0.25, -0.25])
    np.testing.assert_allclose(smoothed_action(first, a2, 0.75), [0.1875, 0.0625])  # 0.75 x 0.25 + 0.25 x a2
    np.testing.assert_allclose(smoothed_action(first, a2, 0.0), a2)  # off
