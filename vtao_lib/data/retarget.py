"""Retargeting human hand keypoints to the Shadow hand (the paper's vector objective, DexPilot style).

Per frame and hand, ``q* = argmin_q sum_i |v_i^R(q) - s v_i^H|^2 + w |q - q_prev|^2`` over 20 vectors
from keypoint 0 (the wrist) to each digit's proximal, middle and distal point and its tip, all in the
forearm frame (so the wrist joints are recovered too); s = ``vector_scale``, w = ``smoothness``. The
variables are the 20 actuated joints (J0 := J1), bounded by ``JOINT_LIMITS``; a projected
Levenberg-Marquardt with a forward-difference Jacobian (one batched FK call per iteration) solves it,
warm-started from the previous frame.
"""

from __future__ import annotations

import numpy as np

from vtao_lib.assets import hand_model as hm
from vtao_lib.data.human_hand import HandProportions, human_keypoints

_ACTUATED = [hm.JOINT_NAMES.index(name) for name in hm.ACTUATED_JOINT_NAMES]
# For each of the 24 joints, the actuated variable that drives it (a coupled J0 follows its J1).
_DRIVER = np.array([hm.ACTUATED_JOINT_NAMES.index(hm.COUPLED_JOINTS.get(n, n)) for n in hm.JOINT_NAMES])
_EXPAND = np.eye(len(_ACTUATED))[_DRIVER]  # (24, 20) dq/dx
_LIMITS = hm.JOINT_LIMITS[_ACTUATED]  # (20, 2)
_NEUTRAL = dict(FFJ2=0.2, FFJ1=0.2, MFJ2=0.2, MFJ1=0.2, RFJ2=0.2, RFJ1=0.2, LFJ2=0.2, LFJ1=0.2, LFJ4=0.1)
_NEUTRAL.update(THJ4=0.4, THJ3=0.4, THJ1=0.2, THJ0=-0.3)
NEUTRAL_Q = np.array([_NEUTRAL.get(n, 0.0) for n in hm.JOINT_NAMES])[_ACTUATED][_DRIVER]  # (24,) first guess
_FD_STEP = 1e-6  # rad


def _check(array, shape: tuple[int, ...], name: str) -> np.ndarray:
    a = np.asarray(array, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    return a


def _vectors(keypoints: np.ndarray) -> np.ndarray:
    """(..., 21, 3) keypoints -> (..., 20, 3) vectors from keypoint 0 to the others."""
    return keypoints[..., 1:, :] - keypoints[..., :1, :]


def vector_residuals(q, human_keypoints, side: str, vector_scale: float = 1.0) -> np.ndarray:
    """(20,) distances (m) between the robot's vectors at q (24,) and vector_scale x the human's (21, 3)."""
    q = _check(q, (len(hm.JOINT_NAMES),), "q")
    human = _check(human_keypoints, (len(hm.KEYPOINT_NAMES), 3), "human_keypoints")
    robot = _vectors(hm.keypoints(q, side))  # (20, 3)
    return np.linalg.norm(robot - vector_scale * _vectors(human), axis=-1)


def suggested_vector_scale(proportions: HandProportions | None = None) -> float:
    """Robot over human keypoint-0-to-middle-fingertip length, both hands at rest (q = 0)."""
    tip = hm.KEYPOINT_NAMES.index("mf_tip")
    robot = np.linalg.norm(_vectors(hm.keypoints(np.zeros(len(hm.JOINT_NAMES)), "right"))[tip - 1])
    human = human_keypoints(np.zeros(22), "right", proportions)
    return float(robot / np.linalg.norm(_vectors(human)[tip - 1]))


class Retargeter:
    """Per-frame vector retargeting of one hand (``side``) onto the Shadow hand."""

    def __init__(
        self, side: str, vector_scale: float = 1.0, smoothness: float = 4e-3, max_iterations: int = 50
    ):
        if side not in hm.SIDE_PREFIX:
            raise ValueError(f"side must be 'right' or 'left', got {side!r}")
        if max_iterations < 1 or smoothness < 0 or vector_scale <= 0:
            raise ValueError("expected max_iterations >= 1, smoothness >= 0 and vector_scale > 0")
        self.side, self.vector_scale = side, float(vector_scale)
        self.smoothness, self.max_iterations = float(smoothness), int(max_iterations)
        self._probe = np.vstack([np.zeros(len(_ACTUATED)), _FD_STEP * np.eye(len(_ACTUATED))])  # (21, 20)

    def _evaluate(self, x: np.ndarray, target: np.ndarray, q_prev: np.ndarray | None):
        """Residual (60 [+ 24],) and Jacobian (60 [+ 24], 20) at the actuated joints x (20,)."""
        vectors = _vectors(hm.keypoints((x + self._probe)[:, _DRIVER], self.side))  # (21, 20, 3)
        residual = (vectors[0] - target).ravel()  # (60,)
        jacobian = ((vectors[1:] - vectors[0]).reshape(len(_ACTUATED), -1) / _FD_STEP).T  # (60, 20)
        if q_prev is None or self.smoothness == 0.0:
            return residual, jacobian
        weight = np.sqrt(self.smoothness)
        residual = np.concatenate([residual, weight * (x[_DRIVER] - q_prev)])
        return residual, np.vstack([jacobian, weight * _EXPAND])

    def retarget(self, human_keypoints, q_prev=None) -> np.ndarray:
        """(21, 3) human keypoints in the forearm frame, previous (24,) q or None -> q (24,), J0 = J1."""
        human = _check(human_keypoints, (len(hm.KEYPOINT_NAMES), 3), "human_keypoints")
        target = self.vector_scale * _vectors(human)  # (20, 3)
        if q_prev is None:
            x = NEUTRAL_Q[_ACTUATED]
        else:
            q_prev = _check(q_prev, (len(hm.JOINT_NAMES),), "q_prev")
            x = q_prev[_ACTUATED]
        x = np.clip(x, _LIMITS[:, 0], _LIMITS[:, 1])  # (20,)
        residual, jacobian = self._evaluate(x, target, q_prev)
        cost, damping = residual @ residual, 1e-3
        for _ in range(self.max_iterations):
            gradient = jacobian.T @ residual  # (20,)
            blocked = ((x <= _LIMITS[:, 0]) & (gradient > 0)) | ((x >= _LIMITS[:, 1]) & (gradient < 0))
            free = ~blocked  # (20,) variables not pushed against a bound
            normal = jacobian[:, free].T @ jacobian[:, free]
            normal[np.diag_indices_from(normal)] += damping * (np.diag(normal) + 1e-9)
            step = np.zeros_like(x)
            step[free] = -np.linalg.solve(normal, gradient[free])
            x_new = np.clip(x + step, _LIMITS[:, 0], _LIMITS[:, 1])
            residual_new, jacobian_new = self._evaluate(x_new, target, q_prev)
            cost_new, tiny_step = residual_new @ residual_new, np.abs(x_new - x).max() < 1e-6
            if cost_new < cost:
                converged = tiny_step or cost - cost_new < 1e-9 * cost
                x, residual, jacobian, cost = x_new, residual_new, jacobian_new, cost_new
                damping = max(damping / 3.0, 1e-7)
                if converged:
                    break
            else:
                damping *= 8.0
                if tiny_step or damping > 1e8:
                    break
        return x[_DRIVER]

    def retarget_sequence(self, keypoints) -> np.ndarray:
        """(T, 21, 3) human keypoints -> (T, 24) q, each frame warm-started from the one before."""
        kp = np.asarray(keypoints, dtype=float)
        if kp.ndim != 3 or kp.shape[1:] != (len(hm.KEYPOINT_NAMES), 3):
            raise ValueError(f"keypoints must have shape (T, {len(hm.KEYPOINT_NAMES)}, 3), got {kp.shape}")
        out = np.empty((len(kp), len(hm.JOINT_NAMES)))  # (T, 24)
        q = None
        for t, frame in enumerate(kp):
            q = out[t] = self.retarget(frame, q)
        return out
