"""The synthetic capture: determinism, stream clocks, physical plausibility of the demonstration, resume."""

from dataclasses import replace

import numpy as np
import pytest

from vtao_lib.config import load_config
from vtao_lib.data.capture import LATENCY, LEAD, capture_shard, capture_trajectory, draw_demonstration
from vtao_lib.data.contact import bottle_cylinders, cylinder_signed_distance, press_depth
from vtao_lib.data.human_hand import tactile_sites
from vtao_lib.data.raw_format import read_raw_trajectory
from vtao_lib.data.trajectory import Channel, PoseChannel, min_jerk


@pytest.fixture(scope="module")
def capture_cfg():
    """4-second demonstrations on a 48 x 36 camera: the smallest the demonstrator allows."""
    cfg = load_config().dataset.capture
    return replace(cfg, min_duration=4.0, max_duration=4.0, mean_duration=4.0, raw_width=48, raw_height=36)


@pytest.fixture(scope="module")
def raw(capture_cfg):
    return capture_trajectory(capture_cfg, seed=5, trajectory=1)


def _arrays(traj) -> dict:
    return {k: v for k, v in vars(traj).items() if isinstance(v, np.ndarray)}


def test_capture_is_bit_for_bit_deterministic(capture_cfg, raw):
    again = capture_trajectory(capture_cfg, seed=5, trajectory=1)
    for name, array in _arrays(raw).items():
        assert np.array_equal(array, _arrays(again)[name]), name
    other = capture_trajectory(capture_cfg, seed=5, trajectory=2)
    assert not np.array_equal(raw.mocap_keypoints[:100], other.mocap_keypoints[:100])


def test_streams_run_on_their_own_clocks(raw):
    for name, t in (("rgb", raw.rgb_t), ("tactile", raw.tactile_t), ("mocap", raw.mocap_t)):
        hz = raw.streams[name]["hz"]
        assert np.all(np.diff(t) > 0), name
        assert np.median(np.diff(t)) == pytest.approx(1.0 / hz, rel=0.02), name
        assert raw.streams[name]["latency"] == LATENCY[name]
        # Each stream starts LEAD s before the video, whose first frame the PC stamps at the epoch; both
        # stamps carry 1 ms (std) of jitter, so their difference is known to about 6 ms (4 std).
        assert t[0] - (raw.rgb_t[0] - LATENCY["rgb"]) == pytest.approx(LATENCY[name] - LEAD[name], abs=6e-3)
    assert len(raw.rgb_frames) == len(raw.rgb_t) == pytest.approx(4.0 * 30, abs=1)


def test_demonstration_turns_the_cap_and_hands_stay_out_of_the_bottle(capture_cfg):
    eight_seconds = replace(capture_cfg, min_duration=8.0, max_duration=8.0, mean_duration=8.0)
    demo, _ = draw_demonstration(eight_seconds, seed=3, trajectory=0)
    t = np.linspace(0.0, demo.duration, 2000)
    cap = demo.cap_angles(t)
    assert np.all(np.diff(cap) >= -1e-12)  # unscrewing only
    assert cap[-1] == pytest.approx(demo.info["cap_angle"])
    assert demo.info["strokes"] >= 1 and cap[-1] > 0.5
    keypoints, to_bottle = demo.keypoints(t), np.linalg.inv(demo.bottle_frames(t))
    cylinders = bottle_cylinders(demo.bottle)
    deepest = 0.0
    for hand, side in enumerate(("right", "left")):
        centres, radii = tactile_sites(keypoints[:, hand], side)
        local = np.einsum("nij,nkj->nki", to_bottle[:, :3, :3], centres) + to_bottle[:, None, :3, 3]
        deepest = max(deepest, press_depth(local, radii, cylinders).max())
    # Fingers squeeze the chosen depth and no further (the grasp solver stops at first contact).
    assert 0.0 < deepest <= demo.info["press_depth"] + 2e-4


def test_signed_distance_to_cylinders_by_hand():
    cylinders = np.array([[0.03, 0.0, 0.10], [0.015, 0.10, 0.12]])  # body r 3 cm, cap r 1.5 cm above it
    points = np.array([[0.04, 0, 0.05], [0, 0, 0.05], [0.02, 0, 0.11], [0.04, 0, 0.11], [0, 0, 0.13]])
    expected = [0.01, -0.03, 0.005, np.hypot(0.01, 0.01), 0.01]
    assert cylinder_signed_distance(points, cylinders) == pytest.approx(expected)


def test_min_jerk_channels_by_hand():
    assert min_jerk(np.array([0.0, 0.5, 1.0])) == pytest.approx([0.0, 0.5, 1.0])
    assert min_jerk(np.array([0.25]))[0] == pytest.approx(10 / 64 - 15 / 256 + 6 / 1024)
    channel = Channel(1).key(1.0, 0.0).key(3.0, 2.0)
    assert channel(np.array([0.0, 2.0, 4.0]))[:, 0] == pytest.approx([0.0, 1.0, 2.0])
    quarter = np.eye(4)
    quarter[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # 90 deg about z
    quarter[:3, 3] = [0.2, 0, 0]
    mid = PoseChannel().key(0.0, np.eye(4)).key(1.0, quarter)(np.array([0.5]))[0]
    assert np.degrees(np.arctan2(mid[1, 0], mid[0, 0])) == pytest.approx(45.0)
    assert mid[:3, 3] == pytest.approx([0.1, 0, 0])
    with pytest.raises(ValueError, match="before the last one"):
        Channel(1).key(1.0, 0.0).key(0.5, 1.0)


def test_an_interrupted_shard_resumes_with_what_is_missing(capture_cfg, tmp_path):
    logs: list[str] = []
    first = capture_shard(capture_cfg, 5, [1, 3], tmp_path, log=logs.append)
    reference = read_raw_trajectory(first[1])
    # Interrupted: trajectory 3 lost, a half-written directory left behind.
    for path in first[1].iterdir():
        path.unlink()
    first[1].rmdir()
    (tmp_path / "traj_0003.tmp").mkdir()
    logs.clear()
    again = capture_shard(capture_cfg, 5, [1, 3], tmp_path, log=logs.append)
    assert any("traj_0001: already captured" in line for line in logs)
    assert any("traj_0003" in line and "written" in line for line in logs)
    redone = read_raw_trajectory(again[1])
    for name, array in _arrays(reference).items():
        assert np.array_equal(array, _arrays(redone)[name]), name


def _still_demo(capture_cfg, **ranges):
    """An 8 s demonstration with every variation off except ``ranges`` (no sway, no lean)."""
    off = dict(placement_range=0.0, head_offset=0.0, head_turn_deg=0.0, head_follow=0.0, head_sway=0.0)
    off.update(lift_height=0.0, lift_tilt_deg=0.0)
    cfg = replace(capture_cfg, min_duration=8.0, max_duration=8.0, mean_duration=8.0, **{**off, **ranges})
    return draw_demonstration(cfg, seed=3, trajectory=0)[0]


def _axis_angle_to(camera: np.ndarray, point: np.ndarray) -> np.ndarray:
    """(N, 4, 4) OpenCV camera frames, (N, 3) points -> (N,) angle (rad) of the ray off the optical axis."""
    ray = point - camera[:, :3, 3]
    ray /= np.linalg.norm(ray, axis=1, keepdims=True)
    return np.arccos(np.clip(np.einsum("ni,ni->n", camera[:, :3, 2], ray), -1.0, 1.0))


def test_bottles_are_placed_over_the_configured_area(capture_cfg):
    positions = np.array([draw_demonstration(capture_cfg, 0, k)[0].bottle_position for k in range(60)])
    assert np.all(np.abs(positions[:, :2]) <= capture_cfg.placement_range) and np.all(positions[:, 2] == 0)
    # Uniform over +-10 cm: a std of 10 / sqrt(3) = 5.8 cm per axis (about 0.9 cm of sampling error at 60).
    assert np.all(np.abs(positions[:, :2].std(axis=0) - 0.1 / np.sqrt(3)) < 0.015)


def test_without_a_turn_the_head_looks_at_the_work(capture_cfg):
    demo = _still_demo(capture_cfg)
    t = np.linspace(0.0, demo.duration, 50)
    assert np.all(_axis_angle_to(demo.camera_frames(t), demo.work_points(t)) < 1e-6)  # arccos near 1: 1e-8


def test_the_head_turns_toward_the_work_and_keeps_its_residual(capture_cfg):
    demo = _still_demo(capture_cfg, head_turn_deg=15.0)
    demo.head_turn = np.array([np.radians(12.0), 0.0])  # a yaw-only start, about the vertical
    t = np.array([0.0, demo.head_settle_time, 6.0])
    cameras, work = demo.camera_frames(t), demo.work_points(t)
    r = demo.head_residual
    yaw = np.radians(12.0) * (r + (1 - r) * np.exp([0.0, -1.0, -6.0 / demo.head_settle_time]))
    # A ray at elevation e turned by yaw about the vertical moves by arccos(sin^2 e + cos^2 e cos yaw).
    ray = work - cameras[:, :3, 3]
    e = np.arcsin(ray[:, 2] / np.linalg.norm(ray, axis=1))
    expected = np.arccos(np.sin(e) ** 2 + np.cos(e) ** 2 * np.cos(yaw))
    assert _axis_angle_to(cameras, work) == pytest.approx(expected, abs=1e-5)


def test_the_left_hand_lifts_tilts_and_sets_the_bottle_down(capture_cfg):
    demo = _still_demo(capture_cfg, lift_height=0.03, lift_tilt_deg=20.0)
    demo.lift_height, demo.lift_tilt = 0.025, np.radians(18.0) * np.array([0.6, 0.8, 0.0])
    t = np.linspace(0.0, demo.duration, 800)
    frames, lifted = demo.bottle_frames(t), demo.lift(t)[:, 0] == 1.0
    assert lifted.any() and not lifted[0] and not lifted[-1]
    held = demo.hold(t)[:, 0]
    # Lifted: 2.5 cm up; 18 deg of tilt, give or take the held bottle's own sway (at most 5 cm, 0.05 rad).
    assert frames[lifted, 2, 3] == pytest.approx(0.025)
    tilt = np.degrees(np.arccos(frames[:, 2, 2]))
    assert np.all(np.abs(tilt[lifted] - 18.0) <= np.degrees(0.05) + 1e-6)
    assert frames[0, 2, 3] == 0.0 and frames[-1, 2, 3] == 0.0 and held[-1] == 1.0
