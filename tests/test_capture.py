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
