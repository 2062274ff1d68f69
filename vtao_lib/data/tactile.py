"""Tactile preprocessing [VTAO Dataset]: per-sensor voltages binarised at lambda = 0.4 V."""

import numpy as np

TACTILE_CHANNELS = 40  # 20 sensors per hand, right then left


def binarise(volts: np.ndarray, threshold_volts: float = 0.4) -> np.ndarray:
    """(..., 40) volts -> (..., 40) uint8, 1 where the voltage is strictly above the threshold."""
    volts = np.asarray(volts)
    if volts.ndim == 0 or volts.shape[-1] != TACTILE_CHANNELS:
        raise ValueError(f"volts: expected (..., {TACTILE_CHANNELS}), got shape {volts.shape}")
    if not np.all(np.isfinite(volts)):
        raise ValueError("volts: values must be finite")
    return (volts > threshold_volts).astype(np.uint8)
