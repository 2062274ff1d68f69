"""Task figures: fixed pixel sizes, byte-identical reruns, the scripted-motion table's shape."""

import struct

import numpy as np
import pytest

from vtao_lib.assets.bottles import make_bottle_set
from vtao_lib.config import DEFAULT_PROFILE, load_config
from vtao_lib.figures import png_provenance
from vtao_lib.figures import task as tf

SMOKE = DEFAULT_PROFILE.parent / "smoke.yaml"
MADE_BY = {"commit": "0123abc", "config": "seed: 0\n", "created_by": "tests/test_task_figures.py"}


@pytest.fixture(scope="module")
def cfg():
    return load_config(SMOKE)


def png_size(path) -> tuple[int, int]:
    """(width, height) from a PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_bottle_gallery_size_and_reruns(cfg, tmp_path):
    bottles = make_bottle_set(cfg.bottles.seed, cfg.bottles.count)
    a = tf.bottle_gallery(bottles, tmp_path / "a" / "bottles.png", MADE_BY, seen=cfg.bottles.seen)
    b = tf.bottle_gallery(bottles, tmp_path / "b.png", MADE_BY, seen=cfg.bottles.seen)
    assert png_size(a) == tf.GALLERY_PX and png_provenance(a) == MADE_BY
    assert a.read_bytes() == b.read_bytes()
    assert b"Software" not in a.read_bytes()
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["bottles.png"]  # no temp file left


def test_ego_views_size_and_reruns(cfg, tmp_path):
    sizes = [64, 32]
    a = tf.ego_views(cfg, sizes, tmp_path / "a.png", MADE_BY)
    b = tf.ego_views(cfg, sizes, tmp_path / "b.png", MADE_BY)
    assert (
        png_size(a) == (tf.EGO_PANEL_PX[0] * len(sizes), tf.EGO_PANEL_PX[1]) and png_provenance(a) == MADE_BY
    )
    assert a.read_bytes() == b.read_bytes()


def test_scene_figure_size(cfg, tmp_path):
    path = tf.scene_figure(cfg, tmp_path / "scene.png", MADE_BY)
    assert png_size(path) == tf.SCENE_PX and png_provenance(path) == MADE_BY


def test_scripted_motion_table_and_plot(cfg, tmp_path):
    steps = 12
    df = tf.scripted_motion(cfg, steps)
    expected = ["step", "time_s", *tf.STAGE1_TERMS, "reward", *tf.MEASURED_COLUMNS, "tactile_on"]
    assert list(df.columns) == expected
    assert len(df) == steps and df["step"].tolist() == list(range(1, steps + 1))
    assert np.isfinite(df.drop(columns="tactile_on").to_numpy(float)).all()
    np.testing.assert_allclose(df["reward"], df[list(tf.STAGE1_TERMS)].sum(axis=1), rtol=1e-9, atol=1e-12)
    again = tf.scripted_motion(cfg, steps)
    assert df.equals(again)  # deterministic
    a = tf.reward_plot(df, tmp_path / "a.png", MADE_BY)
    b = tf.reward_plot(again, tmp_path / "b.png", MADE_BY)
    assert png_size(a) == tf.REWARD_PX and png_provenance(a) == MADE_BY
    assert a.read_bytes() == b.read_bytes()


def test_scripted_motion_runs_past_the_episode_length(cfg):
    steps = cfg.env.episode_length + 3  # the scripted run is not truncated at the profile's length
    assert len(tf.scripted_motion(cfg, steps)) == steps
