"""The paper's processing of a capture: the object state and keypoints land where the demonstration put
them, retargeting stays close, a bad raw trajectory stops the shard with its name, the CLI end to end."""

import json
import shutil
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vtao_lib.config import load_config
from vtao_lib.data import pipeline
from vtao_lib.data.capture import capture_trajectory, draw_demonstration
from vtao_lib.data.dataset import VTAODataset
from vtao_lib.data.process import process_paths, process_trajectory
from vtao_lib.data.raw_format import RawDataError, write_raw_trajectory
from vtao_lib.provenance import config_text


@pytest.fixture(scope="module")
def cfg():
    base = load_config("config/smoke.yaml")
    capture = replace(
        base.dataset.capture,
        min_duration=4.0,
        max_duration=4.0,
        mean_duration=4.0,
        raw_width=48,
        raw_height=36,
    )
    processing = replace(base.dataset.processing, image_size=32)
    dataset = replace(base.dataset, capture=capture, processing=processing)
    return replace(base, env=replace(base.env, image_size=32), dataset=dataset)


@pytest.fixture(scope="module")
def captured(cfg):
    raw = capture_trajectory(cfg.dataset.capture, cfg.seed, 0)
    return raw, process_trajectory(raw, cfg.dataset.processing)


def test_object_state_is_the_true_bottle_pose_in_the_true_camera_frame(cfg, captured):
    raw, demo = captured
    truth, _ = draw_demonstration(cfg.dataset.capture, cfg.seed, 0)
    t = np.arange(len(raw.rgb_t)) / cfg.dataset.capture.rgb_hz  # true times of the video frames
    bottle_in_cam = np.linalg.inv(truth.camera_frames(t)) @ truth.bottle_frames(t)  # (N, 4, 4)
    o = demo["object_state"]  # (N, 9)
    assert len(o) == len(t)  # every frame covered
    assert np.abs(o[:, :3] - bottle_in_cam[:, :3, 3]).max() < 0.005  # m, calibration and marker noise
    rotation_error = Rotation.from_rotvec(o[:, 3:6]).inv() * Rotation.from_matrix(bottle_in_cam[:, :3, :3])
    assert np.degrees(rotation_error.magnitude()).max() < 1.0
    assert o[:, 6:] == pytest.approx(np.broadcast_to(truth.bottle.size, (len(o), 3)))


def test_keypoints_reach_the_camera_frame_and_tactile_is_binary(cfg, captured):
    raw, demo = captured
    truth, _ = draw_demonstration(cfg.dataset.capture, cfg.seed, 0)
    t = np.arange(len(raw.rgb_t)) / cfg.dataset.capture.rgb_hz
    world = truth.keypoints(t)  # (N, 2, 21, 3)
    cam = np.linalg.inv(truth.camera_frames(t))
    expected = np.einsum("nij,nhkj->nhki", cam[:, :3, :3], world) + cam[:, None, None, :3, 3]
    assert np.abs(demo["hand_keypoints"] - expected).max() < 0.006
    assert set(np.unique(demo["tactile"])) <= {0, 1} and demo["tactile"].any()
    assert demo["rgb"].shape == (len(t), 32, 32, 3)
    assert demo["timestamps"][0] == 0.0 and np.diff(demo["timestamps"]).min() > 0


def test_retargeting_of_a_capture_stays_within_10_mm(captured):
    _, demo = captured
    assert demo["attrs"]["retarget_residual_median_m"] < 0.010
    assert demo["joint_pos"].shape[1] == 48


def test_a_corrupt_trajectory_stops_the_shard_with_its_name(cfg, captured, tmp_path):
    raw, _ = captured
    path = write_raw_trajectory(tmp_path, raw)
    data = (path / "mocap.npz").read_bytes()
    (path / "mocap.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(RawDataError, match=r"traj_0000: mocap"):
        process_paths([path], cfg.dataset.processing)
    (path / "mocap.npz").write_bytes(data)
    (path / "calibration.npz").unlink()
    with pytest.raises(RawDataError, match=r"traj_0000: calibration"):
        process_paths([path], cfg.dataset.processing)


def test_pipeline_commands_end_to_end(cfg, tmp_path):
    config = tmp_path / "cfg.yaml"
    config.write_text(config_text(cfg))
    shards = []
    for shard in range(cfg.dataset.capture.shards):
        manifest, out = tmp_path / f"raw/shard_{shard}.json", tmp_path / f"shard_{shard}.h5"
        pipeline.main(["capture", "--config", str(config), "--shard", str(shard),
                       "--raw-root", str(tmp_path / "raw"), "--manifest", str(manifest)])  # fmt: skip
        assert len(json.loads(manifest.read_text())["trajectories"]) == 1
        pipeline.main(["process", "--config", str(config), "--manifest", str(manifest), "--out", str(out)])
        shards.append(str(out))
    merged = tmp_path / "vtao.h5"
    pipeline.main(["merge", "--config", str(config), "--out", str(merged), *shards])
    train = VTAODataset(merged, horizon=5, split="train", image_size=32)
    valid = VTAODataset(merged, horizon=5, split="valid", image_size=32)
    assert len(train) > 0 and len(valid) > 0
    assert set(train.trajectories).isdisjoint(valid.trajectories)
    item = train[0]
    assert item["rgb"].shape == (3, 32, 32) and item["future_actions"].shape == (5, 48)
    shutil.rmtree(tmp_path / "raw")
