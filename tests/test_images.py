"""RGB crop/resize and tactile binarisation on patterns whose results are known by hand."""

import numpy as np
import pytest

from vtao_lib.data.images import crop_and_resize
from vtao_lib.data.tactile import binarise

BLOCKS = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], np.uint8)  # (2, 2, 3)


def test_block_image_resizes_to_its_block_colours_after_the_centre_crop():
    image = np.full((1, 8, 12, 3), 77, np.uint8)  # the 2-px side margins are cropped away
    image[0, :, 2:10] = np.repeat(np.repeat(BLOCKS, 4, axis=0), 4, axis=1)
    out = crop_and_resize(image, out_size=2, crop_fraction=1.0)
    assert out.dtype == np.uint8 and out.shape == (1, 2, 2, 3)
    assert np.array_equal(out[0], BLOCKS)


def test_resize_averages_instead_of_aliasing():
    checkerboard = ((np.indices((8, 8)).sum(axis=0) % 2) * 255).astype(np.uint8)  # (8, 8)
    out = crop_and_resize(np.repeat(checkerboard[None, :, :, None], 3, axis=3), 4)
    assert np.all(np.abs(out.astype(float) - 127.5) <= 1.0)


def test_crop_fraction_keeps_the_centre():
    image = np.zeros((1, 8, 8, 3), np.uint8)
    image[0, 2:6, 2:6] = 200
    assert np.all(crop_and_resize(image, 4, crop_fraction=0.5) == 200)


@pytest.mark.parametrize(
    ("frames", "out_size", "crop_fraction", "message"),
    [
        (np.zeros((1, 8, 6, 3), np.uint8), 4, 1.0, "8 px"),
        (np.zeros((1, 8, 8, 3), np.uint8), 0, 1.0, "out_size"),
        (np.zeros((1, 8, 8, 3), np.float32), 4, 1.0, "uint8"),
        (np.zeros((8, 8, 3), np.uint8), 4, 1.0, "N, H, W, 3"),
    ],
)
def test_impossible_sizes_are_errors(frames, out_size, crop_fraction, message):
    with pytest.raises(ValueError, match=message):
        crop_and_resize(frames, out_size, crop_fraction)


def test_binarise_at_0_4_volts():
    volts = np.zeros((2, 40))
    volts[0, :3] = [0.39, 0.4, 0.41]
    out = binarise(volts)
    assert out.dtype == np.uint8 and out[0, :3].tolist() == [0, 0, 1] and out.sum() == 1
    with pytest.raises(ValueError, match="40"):
        binarise(np.zeros((2, 20)))
    with pytest.raises(ValueError, match="finite"):
        binarise(np.full((1, 40), np.nan))
