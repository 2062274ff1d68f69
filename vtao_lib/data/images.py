"""RGB preprocessing [VTAO Dataset]: centre square crop, then an area-averaging resize (e.g. to 224 px)."""

import numpy as np
from PIL import Image


def crop_and_resize(frames: np.ndarray, out_size: int, crop_fraction: float = 1.0) -> np.ndarray:
    """(N, H, W, 3) uint8 -> (N, out_size, out_size, 3) uint8.

    The crop is the centred square of side round(crop_fraction * H) (it must fit in W); the resize
    averages over each output pixel's footprint (PIL box filter), so downscaling does not alias.
    """
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[3] != 3 or frames.dtype != np.uint8:
        raise ValueError(
            f"frames: expected (N, H, W, 3) uint8, got shape {frames.shape} dtype {frames.dtype}"
        )
    if int(out_size) != out_size or out_size < 1:
        raise ValueError(f"out_size: expected a positive integer, got {out_size}")
    _, height, width, _ = frames.shape
    side = round(crop_fraction * height)
    if not 1 <= side <= min(height, width):
        raise ValueError(
            f"crop: side round({crop_fraction} * {height}) = {side} px does not fit a {width}x{height} image"
        )
    top, left = (height - side) // 2, (width - side) // 2
    crops = frames[:, top : top + side, left : left + side]  # (N, side, side, 3)
    if side == out_size:
        return crops.copy()
    size = (int(out_size), int(out_size))
    resized = [np.asarray(Image.fromarray(crop).resize(size, Image.Resampling.BOX)) for crop in crops]
    return np.stack(resized) if resized else np.zeros((0, *size, 3), np.uint8)
