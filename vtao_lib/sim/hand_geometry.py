"""Engine-free facts about a hand in the task: which links are fingers, where the palm and fingertips are."""

from __future__ import annotations

import numpy as np

from vtao_lib.assets.hand_model import KEYPOINT_NAMES, LINK_NAMES, keypoints

FINGER_LINKS = frozenset(LINK_NAMES) - {"forearm", "wrist", "palm"}
TIP_KEYPOINTS = [KEYPOINT_NAMES.index(f"{d}_tip") for d in ("th", "ff", "mf", "rf", "lf")]
PALM_CENTRE_LOCAL = np.array([0.0, -0.011, 0.035])  # m, palm surface centre in the palm link frame


def fingertips_local(q: np.ndarray, side: str) -> np.ndarray:
    """[5, 3] fingertip points (thumb, ff, mf, rf, lf) in the forearm frame for joint angles q [24]."""
    return keypoints(q, side)[TIP_KEYPOINTS]
