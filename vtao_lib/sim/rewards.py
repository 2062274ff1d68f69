"""The paper's stage-specific rewards (Method C) as pure functions of named quantities.

Stage 1 (bottle fixed): r_1 = r_left1 + r_right1; stage 2 (bottle free): r_2 = r_left2 + r_right1.
The only change to the paper's terms is the bound on the cap speed v_c (``cap_speed_bound``): the paper's
speed term is unbounded, and an unbounded term pays a policy for spinning the cap through simulator
artefacts; the authors' own VTDexManip code clamps it to +-10 rad/s, we clamp tighter (config).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vtao_lib.config import RewardConfig


@dataclass(frozen=True)
class RewardInputs:
    """The named quantities the rewards read, measured by the env each control step."""

    d_h2b: float  # m, left palm to the bottle body's axis point at grasp height
    n_con: int  # left-hand links touching the bottle body
    a_c: float  # rad, cumulative cap rotation in the unscrewing direction
    v_c: float  # rad/s, cap speed averaged over the control step
    c_flag: bool  # right hand touched the cap during the control step
    d_fz: float  # m, mean |z| distance of the right fingertips to the cap's top surface
    d_h2t: float  # m, left palm to its stage-2 target p_t
    d_o2i: float  # m, bottle displacement from its initial position
    d_qua: float  # rad, bottle rotation from its initial orientation, spin included (``quaternion_angle``)


def left_stage1_terms(d_h2b: float, n_con: int, rc: RewardConfig) -> dict[str, float]:
    """r_left1 = alpha1 * d_h2b + alpha2 * N_con."""
    return {"left_distance": rc.alpha1 * d_h2b, "left_contact": rc.alpha2 * n_con}


def right_terms(a_c: float, v_c: float, c_flag: bool, d_fz: float, rc: RewardConfig) -> dict[str, float]:
    """r_right1 = alpha3 * min(a_c, 4) + alpha4 * C_flag * v_c + alpha5 * exp(-10 d_fz), v_c clamped."""
    v_bounded = float(np.clip(v_c, -rc.cap_speed_bound, rc.cap_speed_bound))
    return {
        "right_angle": rc.alpha3 * min(a_c, rc.angle_cap),
        "right_speed": rc.alpha4 * float(c_flag) * v_bounded,
        "right_approach": rc.alpha5 * math.exp(-10.0 * d_fz),
    }


def left_stage2_terms(d_h2t: float, d_o2i: float, d_qua: float, rc: RewardConfig) -> dict[str, float]:
    """r_left2 = beta1 exp(-5 d_h2t) + beta2 exp(-10 d_o2i) + beta3 / (|d_qua| + 1)."""
    return {
        "left_approach": rc.beta1 * math.exp(-5.0 * d_h2t),
        "bottle_stability": rc.beta2 * math.exp(-10.0 * d_o2i),
        "upright": rc.beta3 / (abs(d_qua) + 1.0),
    }


def quaternion_angle(q_bot: np.ndarray, q_ini: np.ndarray) -> float:
    """d_qua = 2 asin(min(|vec(q_bot * conj(q_ini))|, 1)): the rotation angle between two orientations.

    Quaternions are (x, y, z, w) as PyBullet returns them. The paper writes q_bot * q_ini; the difference
    of two orientations needs the conjugate of one of them, which is what its formula's name says.
    """
    x1, y1, z1, w1 = q_bot
    x2, y2, z2, w2 = -q_ini[0], -q_ini[1], -q_ini[2], q_ini[3]
    vec = np.array(
        [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    return 2.0 * math.asin(min(float(np.linalg.norm(vec)), 1.0))


def reward_terms(stage: int, q: RewardInputs, rc: RewardConfig) -> dict[str, float]:
    """Every term of the stage's reward; the reward is their sum."""
    if stage == 1:
        left = left_stage1_terms(q.d_h2b, q.n_con, rc)
    elif stage == 2:
        left = left_stage2_terms(q.d_h2t, q.d_o2i, q.d_qua, rc)
    else:
        raise ValueError(f"stage: expected 1 or 2, got {stage!r}")
    return {**left, **right_terms(q.a_c, q.v_c, q.c_flag, q.d_fz, rc)}


def axis_tilt(q_bot: np.ndarray, q_ini: np.ndarray) -> float:
    """The angle (rad) between the bottle's axis (its +z) now and initially: how far it tipped, without the
    spin about its own axis that ``quaternion_angle`` also counts. Quaternions (x, y, z, w)."""

    def axis(q: np.ndarray) -> np.ndarray:  # [3] third column of the rotation matrix of q
        x, y, z, w = np.asarray(q, dtype=np.float64) / np.linalg.norm(q)
        return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])

    return math.acos(min(max(float(axis(q_bot) @ axis(q_ini)), -1.0), 1.0))


def rotation_vector(rot: np.ndarray) -> np.ndarray:
    """[3] the rotation vector (axis times angle in [0, pi], rad) of a rotation matrix [3, 3], through its
    unit quaternion (Shepperd's method: the largest of w, x, y, z is computed first, so every rotation is
    exact, the half-turns included). Plain floats: the env calls it every control step, where scipy's
    ``Rotation`` costs a hundred times more."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(rot, dtype=np.float64).tolist()
    trace = m00 + m11 + m22
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        w, x, y, z = 0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s
    elif m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        w, x, y, z = (m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s
    elif m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        w, x, y, z = (m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        w, x, y, z = (m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s
    if w < 0.0:  # the same rotation with its angle in [0, pi]
        w, x, y, z = -w, -x, -y, -z
    norm = math.sqrt(x * x + y * y + z * z)
    scale = 2.0 if norm < 1e-12 else 2.0 * math.atan2(norm, w) / norm  # sin(a/2) ~ a/2 near the identity
    return np.array([scale * x, scale * y, scale * z])
