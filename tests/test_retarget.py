"""Vector retargeting: recovery of known robot poses, bounds and coupling, warm start, residuals."""

from dataclasses import replace

import numpy as np
import pytest

from vtao_lib.assets import hand_model as hm
from vtao_lib.data import retarget as rt
from vtao_lib.data.human_hand import HUMAN_JOINT_LIMITS, HandProportions, human_keypoints

SIDES = ("right", "left")
TIPS = [hm.KEYPOINT_NAMES.index(f"{d}_tip") for d in ("th", "ff", "mf", "rf", "lf")]
J0_J1 = [(hm.JOINT_NAMES.index(j0), hm.JOINT_NAMES.index(j1)) for j0, j1 in hm.COUPLED_JOINTS.items()]


def _coupled_random_q(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 24) robot joint angles uniformly within the limits, each J0 set to its J1."""
    q = rng.uniform(hm.JOINT_LIMITS[:, 0], hm.JOINT_LIMITS[:, 1], size=(n, len(hm.JOINT_NAMES)))
    for j0, j1 in J0_J1:
        q[:, j0] = q[:, j1]
    return q


def _human_motion(frames: int, seed: int) -> np.ndarray:
    """(frames, 22) smooth human joint angles at 30 Hz in the central 60 % of the ranges."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None] / 30.0
    freq, phase = rng.uniform(0.2, 0.5, (1, 22)), rng.uniform(0, 2 * np.pi, (1, 22))
    lo, hi = HUMAN_JOINT_LIMITS[:, 0], HUMAN_JOINT_LIMITS[:, 1]
    return lo + (hi - lo) * (0.5 + 0.3 * np.sin(2 * np.pi * freq * t + phase))


@pytest.mark.parametrize("side", SIDES)
def test_recovers_known_robot_poses(side):
    q_true = _coupled_random_q(np.random.default_rng({"right": 0, "left": 1}[side]), 25)
    retargeter = rt.Retargeter(side)
    q = np.array([retargeter.retarget(hm.keypoints(qt, side)) for qt in q_true])  # cold start each
    assert np.median(np.abs(q - q_true)) < 0.05
    assert np.percentile(np.abs(q - q_true).max(axis=1), 80) < 0.05
    tip_error = np.linalg.norm(hm.keypoints(q, side)[:, TIPS] - hm.keypoints(q_true, side)[:, TIPS], axis=-1)
    assert tip_error.max() < 2e-3


@pytest.mark.parametrize("side", SIDES)
def test_limits_and_coupling_for_out_of_reach_input(side):
    q_wild = np.zeros(len(hm.JOINT_NAMES))
    q_wild[[hm.JOINT_NAMES.index(n) for n in ("WRJ0", "FFJ2", "MFJ1", "LFJ3", "THJ3")]] = [
        1.2,
        -0.6,
        2.2,
        0.8,
        2.0,
    ]
    human = 1.4 * hm.keypoints(q_wild, side)  # beyond the limits and too big
    retargeter = rt.Retargeter(side)
    for q in (retargeter.retarget(human), retargeter.retarget(human, rt.NEUTRAL_Q)):
        assert np.all(q >= hm.JOINT_LIMITS[:, 0]) and np.all(q <= hm.JOINT_LIMITS[:, 1])
        for j0, j1 in J0_J1:
            assert q[j0] == q[j1]
        assert q[hm.JOINT_NAMES.index("WRJ0")] == hm.JOINT_LIMITS[hm.JOINT_NAMES.index("WRJ0"), 1]


def test_warm_started_sequence_is_smooth_and_chained():
    human = human_keypoints(_human_motion(40, 2), "left")  # (40, 21, 3)
    retargeter = rt.Retargeter("left", vector_scale=rt.suggested_vector_scale())
    q = retargeter.retarget_sequence(human)  # (40, 24)
    assert q.shape == (40, 24)
    np.testing.assert_array_equal(q[0], retargeter.retarget(human[0]))
    np.testing.assert_array_equal(q[7], retargeter.retarget(human[7], q[6]))
    # The human joints move at most 0.3 x range x 2 pi x 0.5 Hz / 30 Hz < 0.08 rad per frame.
    assert np.abs(np.diff(q, axis=0)).max() < 0.2
    residuals = [
        rt.vector_residuals(qt, h, "left", retargeter.vector_scale) for qt, h in zip(q, human, strict=True)
    ]
    assert np.median(residuals) < 0.010


def test_smoothness_holds_the_previous_pose():
    q_prev = _coupled_random_q(np.random.default_rng(3), 1)[0]
    q_target = _coupled_random_q(np.random.default_rng(4), 1)[0]
    human = hm.keypoints(q_target, "right")
    free = rt.Retargeter("right", smoothness=0.0).retarget(human, q_prev)
    stiff = rt.Retargeter("right", smoothness=10.0).retarget(human, q_prev)
    assert np.abs(stiff - q_prev).max() < 0.05 < np.abs(free - q_prev).max()


def test_vector_residuals_by_hand():
    q = _coupled_random_q(np.random.default_rng(5), 1)[0]
    human = hm.keypoints(q, "right")
    np.testing.assert_allclose(rt.vector_residuals(q, human, "right"), 0.0, atol=1e-15)
    moved = human.copy()
    moved[hm.KEYPOINT_NAMES.index("ff_tip")] += [0.003, 0.0, 0.004]  # 5 mm
    moved += 0.1  # a common shift of all keypoints changes no vector
    expected = np.zeros(20)
    expected[hm.KEYPOINT_NAMES.index("ff_tip") - 1] = 0.005
    np.testing.assert_allclose(rt.vector_residuals(q, moved, "right"), expected, atol=1e-12)
    np.testing.assert_allclose(
        rt.vector_residuals(q, human / 2.0, "right", vector_scale=2.0), 0.0, atol=1e-15
    )


def test_suggested_vector_scale_by_hand():
    # Robot: palm origin to mf tip = (0.011, 0, 0.099 + 0.045 + 0.025 + 0.024 + 0.00705) (hand_model table).
    robot = np.hypot(0.011, 0.099 + 0.045 + 0.025 + 0.024 + 0.00705)
    human = np.hypot(0.005, 0.090 + 0.046 + 0.028 + 0.024)  # default proportions, keypoint 0 to mf tip
    assert rt.suggested_vector_scale() == pytest.approx(robot / human, rel=1e-9)
    default = HandProportions.default()
    bigger = replace(default, knuckles=tuple(tuple(1.1 * np.array(k)) for k in default.knuckles),
                     bones=tuple(tuple(1.1 * np.array(b)) for b in default.bones))  # fmt: skip
    assert rt.suggested_vector_scale(bigger) == pytest.approx(robot / (1.1 * human), rel=1e-9)


def test_bad_inputs_raise():
    retargeter = rt.Retargeter("right")
    with pytest.raises(ValueError, match=r"\(21, 3\)"):
        retargeter.retarget(np.zeros((20, 3)))
    with pytest.raises(ValueError, match=r"\(24,\)"):
        retargeter.retarget(np.zeros((21, 3)), np.zeros(20))
    with pytest.raises(ValueError, match=r"\(T, 21, 3\)"):
        retargeter.retarget_sequence(np.zeros((21, 3)))
    with pytest.raises(ValueError, match=r"\(24,\)"):
        rt.vector_residuals(np.zeros(20), np.zeros((21, 3)), "right")
    with pytest.raises(ValueError, match="side"):
        rt.Retargeter("both")
