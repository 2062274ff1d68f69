"""The whole-file dataset check a job runs before reading: a corrupt part that no job reads is reported,
naming the file, the part and the command that rebuilds it."""

import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

from vtao_lib.data.dataset import VTAODataset
from vtao_lib.data.store import DatasetSchemaError, merge_shards, write_shard
from vtao_lib.data.verify import WORKFLOW_COMMAND, rebuild_command, verify_file

ATTRS = {"config": "dataset: {}", "commit": "abc123", "created_by": "test", "frame_rate": 30.0}
LENGTHS = {0: 3, 1: 4, 2: 5}
S = 4


def demo(trajectory: int) -> dict:
    length = LENGTHS[trajectory]
    return {
        "trajectory": trajectory,
        "bottle_id": 0,
        "rgb": np.full((length, S, S, 3), trajectory, np.uint8),
        "tactile": np.zeros((length, 40), np.uint8),
        "joint_pos": np.zeros((length, 48), np.float32),
        "object_state": np.zeros((length, 9), np.float32),
        "timestamps": np.arange(length) / 30.0,
        "hand_keypoints": np.full((length, 2, 21, 3), 0.1 * trajectory, np.float32),
    }


@pytest.fixture
def dataset(tmp_path):
    shard = write_shard(tmp_path / "shard_0.h5", [demo(t) for t in LENGTHS], ATTRS)
    return merge_shards([shard], tmp_path / "vtao.h5", 0.34, 0, ATTRS)


def flip(path, key: str) -> None:
    """Inverts 8 bytes of the first chunk of ``key`` on disk (its checksum is not rewritten)."""
    with h5py.File(path, "r") as h5:
        offset = h5[key].id.get_chunk_info(0).byte_offset
    with open(path, "r+b") as f:
        f.seek(offset)
        data = f.read(8)
        f.seek(offset)
        f.write(bytes(b ^ 0xFF for b in data))


def test_a_whole_file_reads_back(dataset):
    # 3 demos x 6 arrays (5 and the hand keypoints) + mask/train and mask/valid
    counts = verify_file(dataset)
    assert counts["demos"] == 3 and counts["arrays"] == 3 * 6 + 2
    frames = sum(LENGTHS.values())  # 12
    per_frame = S * S * 3 + 40 + 48 * 4 + 9 * 4 + 8 + 2 * 21 * 3 * 4  # 1,288 bytes
    assert counts["bytes"] == frames * per_frame + 3 * 6  # and the masks: 3 names of 6 bytes, 2 + 1


def test_a_corrupt_part_no_reader_needs_is_reported(dataset):
    flip(dataset, "data/demo_1/hand_keypoints")
    VTAODataset(dataset, horizon=1, split="all")  # pre-training's read (no keypoints) passes over it
    with pytest.raises(DatasetSchemaError, match=r"vtao.h5: demo_1/hand_keypoints: cannot be read"):
        verify_file(dataset)


def test_the_command_names_file_part_and_rebuild_command(dataset):
    flip(dataset, "data/demo_2/rgb")
    command = "snakemake --cores 2 --configfile config/smoke.yaml"
    env = {WORKFLOW_COMMAND: command}
    run = subprocess.run(
        [sys.executable, "-m", "vtao_lib.data.verify", str(dataset), "--rule", "dataset"],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
    )
    assert run.returncode == 1
    first, second = run.stderr.strip().splitlines()
    assert first.startswith(f"{dataset}: demo_2/rgb: cannot be read: its checksum fails")
    assert second == f"the command that rebuilds it: {command} --forcerun dataset"
    assert rebuild_command("process", env) == f"{command} --forcerun process"


def test_a_shard_needs_no_masks_but_a_dataset_does(tmp_path, dataset):
    shard = tmp_path / "shard_0.h5"
    assert verify_file(shard, shard=True)["arrays"] == 3 * 6
    with pytest.raises(DatasetSchemaError, match="mask/train"):
        verify_file(shard)
