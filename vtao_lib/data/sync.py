"""Synchronisation of the tactile and mocap streams to the visual frames [Method A, Data Alignment].

The streams are captured independently (visual 30 Hz, tactile 200 Hz, mocap 1 kHz) and stamped with the
PC's receive time. Each stream reaches the PC with a known latency, so its capture time is
``t_receive - latency``. Rule of ``synchronise``: a visual frame (given at its capture time) is kept when,
for every stream, it lies inside the stream's covered span ``[t_first, t_last]`` (corrected times) and the
nearest corrected sample is at most ``max_gap[stream]`` away; a kept frame takes the nearest sample of every
stream (ties go to the earlier sample). No interpolation: every stored value is one that was measured.
"""

import numpy as np

# Module import, not ``from ... import``: raw_format imports this module too.
from vtao_lib.data import raw_format


def check_timestamps(t: np.ndarray, stream: str, trajectory: str) -> None:
    """Raise RawDataError unless t is a non-empty 1-D finite strictly increasing array."""
    t = np.asarray(t)
    where = f"{trajectory}: {stream}: timestamps"
    if t.ndim != 1 or len(t) == 0:
        raise raw_format.RawDataError(f"{where}: expected a non-empty 1-D array, got shape {t.shape}")
    if not np.issubdtype(t.dtype, np.number):
        raise raw_format.RawDataError(f"{where}: expected numbers, got dtype {t.dtype}")
    not_finite = np.flatnonzero(~np.isfinite(t))
    if len(not_finite):
        raise raw_format.RawDataError(f"{where}: not finite at index {not_finite[0]}")
    not_increasing = np.flatnonzero(np.diff(t) <= 0)
    if len(not_increasing):
        i = not_increasing[0] + 1
        raise raw_format.RawDataError(
            f"{where}: not strictly increasing at index {i} ({float(t[i])} after {float(t[i - 1])})"
        )


def nearest_indices(stream_t: np.ndarray, query_t: np.ndarray) -> np.ndarray:
    """(M,) index into the increasing (N,) stream_t of the sample nearest each query (ties: earlier)."""
    stream_t, query_t = np.asarray(stream_t, np.float64), np.asarray(query_t, np.float64)
    if stream_t.ndim != 1 or len(stream_t) == 0:
        raise ValueError(
            f"nearest_indices: stream_t must be a non-empty 1-D array, got shape {stream_t.shape}"
        )
    after = np.clip(np.searchsorted(stream_t, query_t, side="left"), 0, len(stream_t) - 1)  # (M,)
    before = np.clip(after - 1, 0, None)  # (M,)
    take_before = np.abs(query_t - stream_t[before]) <= np.abs(stream_t[after] - query_t)
    return np.where(take_before, before, after).astype(np.int64)


def synchronise(
    visual_t: np.ndarray,
    streams: dict[str, tuple[np.ndarray, float]],
    max_gap: dict[str, float],
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Match every stream to the visual frames (rule in the module docstring).

    visual_t: (M,) capture times of the visual frames (receive time minus the RGB latency; the caller
    corrects it); streams: name -> ((N,) receive times, latency in s); max_gap: name -> s.
    Returns keep (M,) bool and name -> (K,) indices of the nearest sample for the K kept frames.
    """
    visual_t = np.asarray(visual_t, np.float64)
    check_timestamps(visual_t, "visual", "synchronise")
    missing = sorted(set(streams) - set(max_gap))
    if missing:
        raise ValueError(f"synchronise: no max_gap for streams {missing}")
    keep = np.ones(len(visual_t), dtype=bool)
    nearest = {}
    for name, (receive_t, latency) in streams.items():
        check_timestamps(receive_t, name, "synchronise")
        capture_t = np.asarray(receive_t, np.float64) - latency  # (N,)
        nearest[name] = nearest_indices(capture_t, visual_t)  # (M,)
        gap = np.abs(capture_t[nearest[name]] - visual_t)  # (M,)
        covered = (visual_t >= capture_t[0]) & (visual_t <= capture_t[-1])
        keep &= covered & (gap <= max_gap[name])
    return keep, {name: index[keep] for name, index in nearest.items()}
