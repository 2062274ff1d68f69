"""Timestamp checks and the synchronisation of tactile and mocap samples to the visual frames."""

import numpy as np
import pytest

from vtao_lib.data.raw_format import RawDataError
from vtao_lib.data.sync import check_timestamps, nearest_indices, synchronise

TACTILE_PERIOD, MOCAP_PERIOD = 1 / 200, 1 / 1000
LATENCY = {"tactile": 0.012, "mocap": 0.004}  # 2.4 and 4 periods: uncorrected, the match would be wrong


@pytest.mark.parametrize(
    ("t", "problem"),
    [
        ([0.0, 1.0, 1.0, 2.0], "index 2"),
        ([0.0, 2.0, 1.0], "index 2"),
        ([0.0, np.nan], "index 1"),
        ([], "empty"),
    ],
)
def test_check_timestamps_names_trajectory_stream_and_index(t, problem):
    with pytest.raises(RawDataError, match=problem) as error:
        check_timestamps(np.array(t), "tactile", "traj_0007")
    assert "traj_0007" in str(error.value) and "tactile" in str(error.value)


def test_nearest_indices_ties_go_to_the_earlier_sample():
    assert nearest_indices(np.array([0.0, 1.0, 2.0]), np.array([0.5, 1.5, 1.6, -1.0, 5.0])).tolist() == [
        0,
        1,
        2,
        0,
        2,
    ]


def _capture(rng: np.random.Generator):
    """Streams whose true sample times land on the visual frames' capture times (5 ms grid).

    Visual frames at ~30 Hz on tactile grid points k = round(j * 200 / 30); tactile samples cover grid
    points 10 .. 399 with 26..28 lost (a gap at frame j = 4, k = 27); mocap covers 0 .. 1.49 s.
    Receive stamps = true time + latency + jitter of at most 0.3 periods.
    """
    visual_k = np.round(np.arange(61) * 200 / 30).astype(int)  # (61,) tactile grid points, 0 .. 400
    visual_t = visual_k * TACTILE_PERIOD
    tactile_k = np.setdiff1d(np.arange(10, 400), [26, 27, 28])
    mocap_l = np.arange(0, 1491)  # 1 kHz grid points, 0 .. 1.49 s

    def stamps(true_t, period, latency):
        return true_t + latency + rng.uniform(-0.3, 0.3, len(true_t)) * period

    streams = {
        "tactile": (
            stamps(tactile_k * TACTILE_PERIOD, TACTILE_PERIOD, LATENCY["tactile"]),
            LATENCY["tactile"],
        ),
        "mocap": (stamps(mocap_l * MOCAP_PERIOD, MOCAP_PERIOD, LATENCY["mocap"]), LATENCY["mocap"]),
    }
    return visual_t, visual_k, tactile_k, mocap_l, streams


def test_synchronise_picks_the_true_samples_under_jitter_and_drops_uncovered_frames():
    visual_t, visual_k, tactile_k, mocap_l, streams = _capture(np.random.default_rng(0))
    max_gap = {"tactile": 0.5 * TACTILE_PERIOD, "mocap": 0.5 * MOCAP_PERIOD}
    keep, indices = synchronise(visual_t, streams, max_gap)
    # Frames 0, 1 (k = 0, 7) precede the tactile stream, frame 4 (k = 27) falls in its gap, frames from
    # k = 300 (1.5 s) on follow the mocap's end (1.49 s).
    expected_keep = (visual_k >= 10) & (visual_k != 27) & (visual_k < 300)
    assert keep.tolist() == expected_keep.tolist()
    kept_k = visual_k[keep]
    assert indices["tactile"].tolist() == [int(np.flatnonzero(tactile_k == k)[0]) for k in kept_k]
    assert indices["mocap"].tolist() == (kept_k * 5).tolist()  # mocap grid point l = 5 k, index = l
    assert mocap_l[indices["mocap"]].tolist() == (kept_k * 5).tolist()


def test_synchronise_needs_a_gap_for_every_stream():
    visual_t, _, _, _, streams = _capture(np.random.default_rng(1))
    with pytest.raises(ValueError, match="mocap"):
        synchronise(visual_t, streams, {"tactile": 0.01})
