"""VTAODataset: items, future-action windows at trajectory ends, options and DataLoader workers."""

import pickle

import numpy as np
import pytest
import torch
from test_store import S, make_dataset
from torch.utils.data import DataLoader

from vtao_lib.data.dataset import VTAODataset
from vtao_lib.data.store import DatasetSchemaError

LENGTHS = {1: 4, 2: 6, 3: 5, 4: 3}  # trajectory -> frames; joint_pos of a frame = 100 trajectory + frame


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("dataset"), LENGTHS, validation_fraction=0.25, seed=0)


def _item(dataset, trajectory, frame):
    start = sum(LENGTHS[t] for t in dataset.trajectories[: dataset.trajectories.index(trajectory)])
    item = dataset[start + frame]
    assert (item["demo"], item["frame"]) == (trajectory, frame)
    return item


def test_items_follow_the_stored_frames(path):
    dataset = VTAODataset(path, split="all")
    assert len(dataset) == 18 and dataset.trajectories == [1, 2, 3, 4] and dataset.image_size == S
    item = _item(dataset, 3, 2)
    assert item["rgb"].shape == (3, S, S) and item["rgb"].dtype == torch.float32
    assert torch.allclose(item["rgb"], torch.full((3, S, S), (2 * 10 + 3) / 255.0))
    assert item["tactile"].shape == (40,) and item["tactile"].dtype == torch.float32
    assert torch.equal(item["joint_pos"], torch.full((48,), 302.0))
    assert torch.equal(item["object_state"], torch.arange(9.0) + 3)
    assert dataset[-1]["demo"] == 4 and dataset[-1]["frame"] == 2
    with pytest.raises(IndexError):
        dataset[18]


def _future(item):
    return item["future_actions"][:, 0].tolist(), item["future_valid"].tolist()


def test_future_actions_hold_the_last_frame_at_a_trajectory_end(path):
    dataset = VTAODataset(path, horizon=5, split="all")
    assert _future(_item(dataset, 2, 5)) == ([205.0] * 5, [False] * 5)  # the last frame: 5 copies of itself
    assert _future(_item(dataset, 2, 3)) == (
        [204.0, 205.0, 205.0, 205.0, 205.0],
        [True, True, False, False, False],
    )
    assert _future(_item(dataset, 2, 0)) == ([201.0, 202.0, 203.0, 204.0, 205.0], [True] * 5)
    assert _future(_item(dataset, 1, 3)) == ([103.0] * 5, [False] * 5)  # never the next trajectory's frames
    assert _item(dataset, 2, 3)["future_actions"].shape == (5, 48)
    empty = VTAODataset(path, horizon=0, split="all")[0]
    assert empty["future_actions"].shape == (0, 48) and empty["future_valid"].shape == (0,)


def test_splits_are_disjoint_trajectories(path):
    train, valid = VTAODataset(path, split="train"), VTAODataset(path, split="valid")
    assert sorted(train.trajectories + valid.trajectories) == [1, 2, 3, 4] and len(valid.trajectories) == 1
    assert len(train) + len(valid) == 18


def test_options_fail_clearly(path):
    assert "rgb" not in VTAODataset(path, split="all", require=("tactile", "joint_pos"))[0]
    with pytest.raises(DatasetSchemaError, match="hand_keypoints"):
        VTAODataset(path, require=("rgb", "hand_keypoints"))
    with pytest.raises(DatasetSchemaError, match=f"{S} px.*image_size 224"):
        VTAODataset(path, image_size=224)
    with pytest.raises(ValueError, match="depth"):
        VTAODataset(path, require=("depth",))


def test_statistics(path):
    dataset = VTAODataset(path, split="all")
    stats = dataset.statistics()
    joint_pos = np.concatenate([100.0 * t + np.arange(n) for t, n in LENGTHS.items()])  # (18,)
    assert stats["joint_pos"]["mean"].dtype == np.float32
    assert np.allclose(stats["joint_pos"]["mean"], joint_pos.mean()) and np.allclose(
        stats["joint_pos"]["std"], joint_pos.std()
    )
    object_state_std = np.std(np.concatenate([np.full(n, t) for t, n in LENGTHS.items()]))
    assert np.allclose(stats["object_state"]["std"], object_state_std)


def test_dataloader_workers_give_the_same_items(path):
    in_memory = VTAODataset(path, split="all")
    on_disk = VTAODataset(path, split="all", in_memory=False)
    on_disk[0]  # a handle opened in this process must not be reused by the workers
    assert torch.equal(pickle.loads(pickle.dumps(on_disk))[7]["rgb"], in_memory[7]["rgb"])  # spawned workers
    batches = list(DataLoader(on_disk, batch_size=4, num_workers=2, shuffle=False))
    expected = list(DataLoader(in_memory, batch_size=4, num_workers=0, shuffle=False))
    assert len(batches) == len(expected) == 5
    for got, want in zip(batches, expected, strict=True):
        assert got.keys() == want.keys()
        for key in want:
            assert torch.equal(got[key], want[key]), key
