"""Shared test setup and helpers.

MuJoCo renders offscreen through EGL (set before any test module imports mujoco). The fixtures
``make_synthetic_dataset`` (a tiny VTAO dataset for the tests of pre-training and RL) and
``make_cylinder_bottle`` (a user bottle's meshes on disk) hand the tests the helpers below.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from vtao_lib.data.store import merge_shards, write_shard  # noqa: E402

ATTRS = {"config": "dataset: {}", "commit": "test", "created_by": "test", "frame_rate": 30.0}


def synthetic_demo(trajectory: int, length: int, size: int, rng: np.random.Generator) -> dict:
    """One demo of ``length`` frames of ``size`` px: random images, smooth joints and object state."""
    t = np.arange(length)[:, None] / 10.0  # [N, 1]
    state = np.array([0.0, 0.1, 0.4, 0.1, -0.2, 0.3, 0.06, 0.15, 0.06], np.float32)
    return {
        "trajectory": trajectory,
        "bottle_id": trajectory % 2,
        "rgb": rng.integers(0, 256, (length, size, size, 3), dtype=np.uint8),
        "tactile": (rng.random((length, 40)) > 0.7).astype(np.uint8),
        "joint_pos": (0.3 * np.sin(t + np.arange(48) / 7.0)).astype(np.float32),
        "object_state": (state + 0.01 * np.sin(t + trajectory + np.arange(9))).astype(np.float32),
        "timestamps": np.arange(length) / 30.0,
    }


def synthetic_dataset(directory: Path, lengths: dict[int, int], size: int) -> Path:
    """4 trajectories (ids 0-3, frames ``lengths[id]``) in two shards, merged with half held out."""
    rng = np.random.default_rng(0)
    shards = [
        write_shard(
            directory / f"shard_{i}.h5",
            [synthetic_demo(t, lengths[t], size, rng) for t in (i, i + 2)],
            ATTRS,
        )
        for i in range(2)
    ]
    return merge_shards(shards, directory / "vtao.h5", 0.5, 0, ATTRS)


def write_cylinder_bottle(
    folder: Path, body_radius: float, body_height: float, cap_radius: float, cap_height: float
) -> tuple[Path, Path]:
    """A user bottle as two STL cylinders in the bottle frame (body from z = 0, cap on top):
    ``folder/body.stl`` and ``folder/cap.stl``."""
    import trimesh

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for part, radius, height, bottom in (
        ("body", body_radius, body_height, 0.0),
        ("cap", cap_radius, cap_height, body_height),
    ):
        centre = trimesh.transformations.translation_matrix([0, 0, bottom + height / 2])
        trimesh.creation.cylinder(radius, height, transform=centre).export(folder / f"{part}.stl")
        paths.append(folder / f"{part}.stl")
    return paths[0], paths[1]


@pytest.fixture(scope="session")
def make_synthetic_dataset():
    """``synthetic_dataset(directory, lengths, size)`` -> the merged dataset's path."""
    return synthetic_dataset


@pytest.fixture(scope="session")
def make_cylinder_bottle():
    """``write_cylinder_bottle(folder, body_radius, body_height, cap_radius, cap_height)`` -> (body, cap)."""
    return write_cylinder_bottle
