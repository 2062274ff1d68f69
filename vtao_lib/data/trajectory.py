"""Keyframed motion: minimum-jerk interpolation of scalars, vectors and rigid poses between keyframes.

A human reaching and grasping moves close to a minimum-jerk profile between rest points (Flash & Hogan,
1985); the demonstrator describes each channel (hand pose, finger curl, turn angle) by keyframes and
these functions evaluate it at any time, so that every stream is sampled from the same continuous motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile 10 s^3 - 15 s^4 + 6 s^5 of s in [0, 1] (clipped outside)."""
    s = np.clip(s, 0.0, 1.0)
    return np.clip(s**3 * (10.0 - 15.0 * s + 6.0 * s * s), 0.0, 1.0)


def _segments(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the keyframe segment of each query time and the min-jerk phase inside it."""
    idx = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)  # (N,)
    span = times[idx + 1] - times[idx]
    s = np.where(span > 0, (t - times[idx]) / np.where(span > 0, span, 1.0), 1.0)
    return idx, min_jerk(s)


@dataclass
class Channel:
    """A vector channel given by keyframes (time, value), held constant outside them."""

    dim: int
    times: list[float] = field(default_factory=list)
    values: list[np.ndarray] = field(default_factory=list)

    def key(self, time: float, value) -> Channel:
        """Add a keyframe at ``time`` (not before the last one)."""
        value = np.broadcast_to(np.asarray(value, dtype=float), (self.dim,)).copy()
        if self.times and time < self.times[-1]:
            raise ValueError(f"keyframe at {time:.3f} s comes before the last one ({self.times[-1]:.3f} s)")
        self.times.append(float(time))
        self.values.append(value)
        return self

    def hold(self, time: float) -> Channel:
        """Keep the last value until ``time``."""
        return self.key(time, self.values[-1])

    @property
    def last(self) -> np.ndarray:
        return self.values[-1]

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Values at times t (N,) -> (N, dim)."""
        times, values = np.asarray(self.times), np.asarray(self.values)  # (K,), (K, dim)
        if len(times) == 1:
            return np.repeat(values, len(t), axis=0)
        idx, s = _segments(times, np.asarray(t, dtype=float))
        return values[idx] + s[:, None] * (values[idx + 1] - values[idx])


@dataclass
class PoseChannel:
    """A rigid-pose channel: positions interpolated with min-jerk, rotations slerped with the same phase."""

    times: list[float] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)
    rotations: list[np.ndarray] = field(default_factory=list)

    def key(self, time: float, frame: np.ndarray) -> PoseChannel:
        """Add a keyframe: frame (4, 4)."""
        if self.times and time < self.times[-1]:
            raise ValueError(f"keyframe at {time:.3f} s comes before the last one ({self.times[-1]:.3f} s)")
        self.times.append(float(time))
        self.positions.append(np.asarray(frame[:3, 3], dtype=float).copy())
        self.rotations.append(np.asarray(frame[:3, :3], dtype=float).copy())
        return self

    def hold(self, time: float) -> PoseChannel:
        return self.key(time, self.last)

    @property
    def last(self) -> np.ndarray:
        frame = np.eye(4)
        frame[:3, :3], frame[:3, 3] = self.rotations[-1], self.positions[-1]
        return frame

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Frames at times t (N,) -> (N, 4, 4)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((len(t), 4, 4))
        out[:, 3, 3] = 1.0
        times, pos = np.asarray(self.times), np.asarray(self.positions)  # (K,), (K, 3)
        if len(times) == 1:
            out[:, :3, :3], out[:, :3, 3] = self.rotations[0], pos[0]
            return out
        idx, s = _segments(times, t)
        out[:, :3, 3] = pos[idx] + s[:, None] * (pos[idx + 1] - pos[idx])
        keys = Rotation.from_matrix(np.asarray(self.rotations))
        # Slerp over a virtual time axis 0..K-1 so that each segment uses its own min-jerk phase.
        virtual = np.clip(idx + s, 0.0, len(times) - 1)  # round-off can step past the last keyframe
        out[:, :3, :3] = Slerp(np.arange(len(times)), keys)(virtual).as_matrix()
        return out
