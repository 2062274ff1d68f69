"""The HDF5 dataset: shards, merge, the trajectory-level split and schema errors."""

import shutil

import h5py
import numpy as np
import pytest

from vtao_lib.data.dataset import VTAODataset
from vtao_lib.data.store import (
    DatasetSchemaError,
    check_schema,
    merge_shards,
    split_trajectories,
    write_shard,
)

S = 4
ATTRS = {"config": "dataset: {}", "commit": "abc123", "created_by": "test", "frame_rate": 30.0}


def make_demo(trajectory: int, length: int, keypoints: bool = False) -> dict:
    """Arrays whose values identify trajectory and frame (joint_pos = 100 trajectory + frame)."""
    frames = np.arange(length)
    demo = {
        "trajectory": trajectory,
        "bottle_id": trajectory % 3,
        "rgb": np.broadcast_to((frames * 10 + trajectory)[:, None, None, None], (length, S, S, 3)).astype(
            np.uint8
        ),
        "tactile": (np.arange(length * 40).reshape(length, 40) % 2).astype(np.uint8),
        "joint_pos": np.repeat((100.0 * trajectory + frames)[:, None], 48, axis=1).astype(np.float32),
        "object_state": np.tile(np.arange(9.0, dtype=np.float32), (length, 1)) + trajectory,
        "timestamps": frames / 30.0,
        "attrs": {"person_seed": 7},
    }
    if keypoints:
        demo["hand_keypoints"] = np.zeros((length, 2, 21, 3), np.float32)
    return demo


def make_dataset(directory, lengths: dict[int, int], validation_fraction=0.5, seed=0):
    """Two shards (alternate trajectories) merged into directory / vtao.hdf5."""
    ids = sorted(lengths)
    shards = [
        write_shard(directory / f"shard_{i}.hdf5", [make_demo(t, lengths[t]) for t in ids[i::2]], ATTRS)
        for i in range(2)
    ]
    return merge_shards(shards, directory / "vtao.hdf5", validation_fraction, seed, ATTRS)


@pytest.fixture(scope="module")
def merged(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("store"), {3: 5, 1: 4, 12: 3, 2: 6})


def test_merge_round_trip(merged):
    with h5py.File(merged, "r") as h5:
        assert h5.attrs["schema"] == "vtao-dataset" and h5.attrs["version"] == 2
        assert h5.attrs["config"] == ATTRS["config"] and h5.attrs["commit"] == "abc123"
        assert list(h5["data"]) == ["demo_1", "demo_2", "demo_3", "demo_12"]  # by trajectory id
        assert h5["data"].attrs["total"] == 18 and h5["data"].attrs["frame_rate"] == 30.0
        demo = h5["data/demo_3"]
        expected = make_demo(3, 5)
        for key in ("rgb", "tactile", "joint_pos", "object_state", "timestamps"):
            assert np.array_equal(demo[key][()], expected[key]), key
        assert demo["joint_pos"].dtype == np.float32 and demo["timestamps"].dtype == np.float64
        assert demo["rgb"].chunks == (1, S, S, 3) and demo["rgb"].compression == "lzf"
        assert dict(demo.attrs) == {"trajectory": 3, "bottle_id": 0, "num_samples": 5, "person_seed": 7}
        train, valid = (set(h5[f"mask/{s}"][()]) for s in ("train", "valid"))
    assert train | valid == {b"demo_1", b"demo_2", b"demo_3", b"demo_12"} and not train & valid
    assert len(valid) == 2


def test_optional_hand_keypoints(tmp_path):
    path = write_shard(tmp_path / "k.hdf5", [make_demo(0, 2, keypoints=True)], ATTRS)
    with h5py.File(path, "r") as h5:
        assert h5["data/demo_0/hand_keypoints"].shape == (2, 2, 21, 3)


def test_split_is_by_trajectory_deterministic_and_never_empty():
    ids = [5, 1, 9, 3]
    assert split_trajectories(ids, 0.25, seed=3) == split_trajectories(ids, 0.25, seed=3)
    train, valid = split_trajectories(ids, 0.25, seed=3)
    chosen = np.random.default_rng(3).permutation(4)[:1]  # one of the sorted ids [1, 3, 5, 9]
    assert valid == [[1, 3, 5, 9][chosen[0]]] and sorted(train + valid) == [1, 3, 5, 9]
    assert len(split_trajectories([1, 2], 0.01, seed=0)[1]) == 1  # at least one validation demo
    assert split_trajectories([1, 2], 0.0, seed=0) == ([1, 2], [])
    assert split_trajectories([4], 0.5, seed=0) == ([4], [])  # never all of them
    draws = {tuple(split_trajectories(list(range(10)), 0.3, seed=s)[1]) for s in range(5)}
    assert len(draws) > 1


def test_same_seed_same_masks(tmp_path):
    masks = []
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        with h5py.File(make_dataset(tmp_path / name, {1: 2, 2: 2, 3: 2, 4: 2}, 0.5, seed=9), "r") as h5:
            masks.append([h5[f"mask/{s}"][()].tolist() for s in ("train", "valid")])
    assert masks[0] == masks[1]


def test_duplicate_demo_names_name_both_shards(tmp_path):
    a = write_shard(tmp_path / "a.hdf5", [make_demo(1, 2)], ATTRS)
    b = write_shard(tmp_path / "b.hdf5", [make_demo(1, 3)], ATTRS)
    with pytest.raises(ValueError, match="demo_1.*a.hdf5.*b.hdf5"):
        merge_shards([a, b], tmp_path / "out.hdf5", 0.0, 0, ATTRS)
    assert not (tmp_path / "out.hdf5").exists() and not (tmp_path / "out.hdf5.tmp").exists()


def test_bad_demo_leaves_no_shard(tmp_path):
    demo = make_demo(1, 3)
    demo["joint_pos"] = demo["joint_pos"][:, :47]
    with pytest.raises(DatasetSchemaError, match="demo_1/joint_pos"):
        write_shard(tmp_path / "s.hdf5", [demo], ATTRS)
    assert list(tmp_path.iterdir()) == []


def _delete(h5, key):
    del h5[key]


def _replace(h5, key, shape, checksum=True):
    del h5[key]
    h5.create_dataset(key, data=np.zeros(shape, np.float32), fletcher32=checksum)


SCHEMA_ERRORS = {  # case -> (words of the error, change)
    "missing key": ("demo_2/tactile: missing", lambda h5: _delete(h5, "data/demo_2/tactile")),
    "wrong shape": ("demo_3/joint_pos: shape", lambda h5: _replace(h5, "data/demo_3/joint_pos", (5, 47))),
    "wrong dtype": ("demo_1/tactile: dtype", lambda h5: _replace(h5, "data/demo_1/tactile", (4, 40))),
    "length": ("demo_1/object_state: length 3", lambda h5: _replace(h5, "data/demo_1/object_state", (3, 9))),
    "version": ("version 3", lambda h5: h5.attrs.modify("version", 3)),
    "no checksum": (
        "demo_3/joint_pos: written without its fletcher32 checksum",
        lambda h5: _replace(h5, "data/demo_3/joint_pos", (5, 48), checksum=False),
    ),
    "schema": ("schema", lambda h5: h5.attrs.modify("schema", "robomimic")),
    "mask": ("mask/valid", lambda h5: _delete(h5, "mask/valid")),
}


@pytest.mark.parametrize("case", SCHEMA_ERRORS)
def test_schema_errors_name_the_demo_and_key(merged, tmp_path, case):
    words, change = SCHEMA_ERRORS[case]
    broken = shutil.copy(merged, tmp_path / "broken.hdf5")
    with h5py.File(broken, "a") as h5:
        change(h5)
    with pytest.raises(DatasetSchemaError, match=words):
        check_schema(broken)


def test_flipped_bytes_fail_their_checksum_naming_the_demo_and_key(merged, tmp_path):
    broken = shutil.copy(merged, tmp_path / "flipped.hdf5")
    with h5py.File(broken, "r") as h5:
        offset = h5["data/demo_2/object_state"].id.get_chunk_info(0).byte_offset
    with open(broken, "r+b") as f:  # 16 bytes of demo_2's object_state, inverted on disk
        f.seek(offset)
        data = f.read(16)
        f.seek(offset)
        f.write(bytes(b ^ 0xFF for b in data))
    with pytest.raises(
        DatasetSchemaError, match=r"flipped.hdf5: demo_2/object_state: cannot be read: its checksum"
    ):
        VTAODataset(broken, horizon=2, split="all", require=("tactile", "joint_pos", "object_state"))


def test_a_truncated_file_is_named(merged, tmp_path):
    truncated = tmp_path / "truncated.hdf5"
    truncated.write_bytes(merged.read_bytes()[:3000])
    with pytest.raises(
        DatasetSchemaError, match=r"truncated.hdf5: not a readable HDF5 file \(truncated or corrupt"
    ):
        check_schema(truncated)


def test_non_finite_values_are_refused_naming_the_frame(merged, tmp_path):
    broken = shutil.copy(merged, tmp_path / "nan.hdf5")
    with h5py.File(broken, "a") as h5:
        h5["data/demo_12/joint_pos"][1, 5] = np.nan  # through h5py: the checksum is rewritten and holds
    with pytest.raises(DatasetSchemaError, match="nan.hdf5: demo_12/joint_pos: non-finite values at frame 1"):
        VTAODataset(broken, horizon=2, split="all", require=("tactile", "joint_pos", "object_state"))
