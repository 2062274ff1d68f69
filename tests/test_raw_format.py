"""The raw trajectory format: round trip, atomic writes and every kind of bad input."""

import dataclasses
import json

import numpy as np
import pytest

from vtao_lib.data.raw_format import (
    RawDataError,
    RawTrajectory,
    list_raw_trajectories,
    read_raw_trajectory,
    write_raw_trajectory,
)

N_V, N_C, N_M, H, W = 4, 20, 50, 6, 8


def _trajectory(trajectory: int = 3) -> RawTrajectory:
    rng = np.random.default_rng(trajectory)
    quat = np.array([0.0, 0.0, 0.0, 1.0])
    return RawTrajectory(
        trajectory=trajectory,
        bottle_id=11,
        bottle_size=np.array([0.06, 0.12, 0.06]),
        person_seed=5,
        streams={
            "rgb": {"hz": 30.0, "latency": 0.03},
            "tactile": {"hz": 200.0, "latency": 0.01},
            "mocap": {"hz": 1000.0, "latency": 0.002},
        },  # fmt: skip
        camera_K=np.array([[100.0, 0.0, 4.0], [0.0, 100.0, 3.0], [0.0, 0.0, 1.0]]),
        rgb_t=np.arange(N_V) / 30.0,
        rgb_frames=rng.integers(0, 256, (N_V, H, W, 3), dtype=np.uint8),
        tactile_t=np.arange(N_C) / 200.0,
        tactile_volts=rng.uniform(0, 1, (N_C, 40)).astype(np.float32),
        mocap_t=np.arange(N_M) / 1000.0,
        mocap_keypoints=rng.normal(size=(N_M, 2, 21, 3)).astype(np.float32),
        mocap_forearm_pose=np.tile(np.r_[0.1, 0.2, 0.3, quat], (N_M, 2, 1)),
        mocap_bottle_pose=np.tile(np.r_[0.0, 0.0, 0.1, quat], (N_M, 1)),
        mocap_cap_angle=np.linspace(0.0, 3.0, N_M),
        mocap_head_pose=np.tile(np.r_[-0.3, 0.0, 0.45, quat], (N_M, 1)),
        calibration_board_world=rng.normal(size=(2, 4, 3)),
        calibration_head_pose=np.tile(np.r_[-0.3, 0.0, 0.45, quat], (2, 1)),
        calibration_board_camera=rng.normal(size=(2, 4, 3)),
        demonstration={"turns": 2, "final_cap_angle": 3.0},
    )


@pytest.fixture
def written(tmp_path):
    return write_raw_trajectory(tmp_path, _trajectory())


def test_round_trip(written):
    assert written.name == "traj_0003"
    assert sorted(p.name for p in written.iterdir()) == [
        "calibration.npz", "meta.json", "mocap.npz", "rgb.npz", "tactile.npz"
    ]  # fmt: skip
    back, original = read_raw_trajectory(written), _trajectory()
    for f in dataclasses.fields(RawTrajectory):
        a, b = getattr(back, f.name), getattr(original, f.name)
        if isinstance(b, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), f.name
        else:
            assert a == b, f.name
    meta = json.loads((written / "meta.json").read_text())
    assert (
        meta["camera"]["width"] == W and meta["camera"]["height"] == H and len(meta["tactile_sensors"]) == 20
    )


def test_listing_skips_unfinished_builds_and_sorts_by_id(tmp_path):
    for k in (10, 2):
        write_raw_trajectory(tmp_path, _trajectory(k))
    (tmp_path / "traj_0005.tmp").mkdir()  # a killed writer's leftover
    assert [p.name for p in list_raw_trajectories(tmp_path)] == ["traj_0002", "traj_0010"]


def test_interrupted_write_leaves_no_trajectory(tmp_path, monkeypatch):
    def fail(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", fail)  # rgb.npz (compressed) is written, tactile.npz is not
    with pytest.raises(KeyboardInterrupt):
        write_raw_trajectory(tmp_path, _trajectory())
    assert list(tmp_path.iterdir()) == [] and list_raw_trajectories(tmp_path) == []


def test_writer_refuses_bad_data_and_existing_trajectories(tmp_path, written):
    bad = dataclasses.replace(_trajectory(4), tactile_volts=np.zeros((N_C - 1, 40), np.float32))
    with pytest.raises(RawDataError, match="tactile"):
        write_raw_trajectory(tmp_path, bad)
    assert not (tmp_path / "traj_0004").exists() and not (tmp_path / "traj_0004.tmp").exists()
    with pytest.raises(FileExistsError):
        write_raw_trajectory(tmp_path, _trajectory())
    write_raw_trajectory(tmp_path, dataclasses.replace(_trajectory(), bottle_id=12), overwrite=True)
    assert read_raw_trajectory(written).bottle_id == 12


def _truncate(path, keep_fraction):
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep_fraction)])


def _zero_middle(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 16] = bytes(16)
    path.write_bytes(bytes(data))


def _rewrite(path, **changes):
    with np.load(path) as npz:
        arrays = {key: npz[key] for key in npz.files}
    arrays.update(changes)
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})


def _set_meta(path, **changes):
    meta = json.loads(path.read_text())
    meta.update(changes)
    path.write_text(json.dumps(meta))


BACKWARDS_T = np.r_[0.0, 0.002, 0.001, 0.003:0.05:0.001]  # (50,) mocap t, index 2 goes back in time
VOLTS_SHORT = np.zeros((N_C - 1, 40), np.float32)
FRAMES_UINT16 = np.zeros((N_V, H, W, 3), np.uint16)
CORRUPTIONS = {  # case -> (stream named in the error, words of the error, corruption of the directory)
    "truncated rgb": ("rgb", "corrupt", lambda d: _truncate(d / "rgb.npz", 0.5)),
    "truncated mocap header": ("mocap", "corrupt", lambda d: _truncate(d / "mocap.npz", 0.01)),
    "zeroed tactile bytes": ("tactile", "corrupt", lambda d: _zero_middle(d / "tactile.npz")),
    "missing calibration": ("calibration", "missing file", lambda d: (d / "calibration.npz").unlink()),
    "length mismatch": ("tactile", "19 samples", lambda d: _rewrite(d / "tactile.npz", volts=VOLTS_SHORT)),
    "missing key": ("tactile", "missing array", lambda d: _rewrite(d / "tactile.npz", volts=None)),
    "wrong dtype": ("rgb", "uint8", lambda d: _rewrite(d / "rgb.npz", frames=FRAMES_UINT16)),
    "wrong shape": ("mocap", "head_pose", lambda d: _rewrite(d / "mocap.npz", head_pose=np.zeros((N_M, 6)))),
    "backwards time": ("mocap", "index 2", lambda d: _rewrite(d / "mocap.npz", t=BACKWARDS_T)),
    "version mismatch": ("meta", "version 2", lambda d: _set_meta(d / "meta.json", version=2)),
    "sensor order": ("meta", "tactile_sensors", lambda d: _set_meta(d / "meta.json", tactile_sensors=[])),
}


@pytest.mark.parametrize("case", CORRUPTIONS)
def test_bad_input_names_trajectory_and_stream(written, case):
    stream, words, corrupt = CORRUPTIONS[case]
    corrupt(written)
    with pytest.raises(RawDataError, match=words) as error:
        read_raw_trajectory(written)
    assert str(error.value).startswith(f"traj_0003: {stream}: "), str(error.value)
