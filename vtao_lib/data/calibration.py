"""Rigid transforms and the head camera calibration of [Method A, Data Alignment].

The mocap sees the calibration board's markers and the headset's rigid body in the world frame; the camera
locates the same markers in its own frame. Mapping the world markers into the rigid-body frame (inverse head
pose) and fitting camera-frame points to them gives ``T_cam_from_head``, the transform that brings the mocap's
bottle pose and hand keypoints into the camera frame in which the dataset stores them.

Poses are ``[x, y, z, qx, qy, qz, qw]`` (scipy ``Rotation`` quaternion order); transforms are 4x4 matrices
with ``p_a = T_a_from_b @ p_b``.
"""

import numpy as np
from scipy.spatial.transform import Rotation

_COLLINEAR_RTOL = 1e-9  # second singular value / first of centred points below this: collinear


def _check_points(name: str, points: np.ndarray) -> None:
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{name}: expected (N, 3) points, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name}: points must be finite")
    singular = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)  # (3,)
    if singular[1] <= _COLLINEAR_RTOL * max(singular[0], 1e-300):
        raise ValueError(
            f"{name}: points are degenerate (collinear or coincident), the rotation is undefined"
        )


def umeyama(
    src: np.ndarray, dst: np.ndarray, with_scale: bool = False
) -> tuple[np.ndarray, np.ndarray, float]:
    """Least-squares ``dst ~ s R src + t`` (Umeyama 1991; Kabsch when ``with_scale`` is False, s = 1).

    src, dst: (N, 3) corresponding points, N >= 3, not collinear. Returns R (3, 3) proper rotation
    (reflections are excluded), t (3,), s.
    """
    src, dst = np.asarray(src, dtype=np.float64), np.asarray(dst, dtype=np.float64)
    if src.shape != dst.shape:
        raise ValueError(f"umeyama: src shape {src.shape} and dst shape {dst.shape} differ")
    if src.ndim != 2 or src.shape[0] < 3:
        raise ValueError(f"umeyama: need at least 3 point pairs of shape (N, 3), got shape {src.shape}")
    _check_points("umeyama src", src)
    _check_points("umeyama dst", dst)
    src_mean, dst_mean = src.mean(axis=0), dst.mean(axis=0)  # (3,)
    src_c, dst_c = src - src_mean, dst - dst_mean  # (N, 3)
    covariance = dst_c.T @ src_c / len(src)  # (3, 3)
    u, singular, vt = np.linalg.svd(covariance)
    sign = np.ones(3)
    sign[2] = np.sign(np.linalg.det(u) * np.linalg.det(vt))  # reflection fix: det(R) = +1
    rotation = u @ np.diag(sign) @ vt
    scale = float(singular @ sign / np.mean(np.sum(src_c**2, axis=1))) if with_scale else 1.0
    translation = dst_mean - scale * rotation @ src_mean
    return rotation, translation, scale


def pose_to_matrix(pose: np.ndarray) -> np.ndarray:
    """(..., 7) [x, y, z, qx, qy, qz, qw] -> (..., 4, 4) transforms (quaternions are normalised)."""
    pose = np.asarray(pose, dtype=np.float64)
    if pose.shape[-1] != 7:
        raise ValueError(f"pose: expected (..., 7) [x, y, z, qx, qy, qz, qw], got shape {pose.shape}")
    flat = pose.reshape(-1, 7)  # (B, 7)
    matrix = np.tile(np.eye(4), (len(flat), 1, 1))  # (B, 4, 4)
    matrix[:, :3, :3] = Rotation.from_quat(flat[:, 3:]).as_matrix()
    matrix[:, :3, 3] = flat[:, :3]
    return matrix.reshape(*pose.shape[:-1], 4, 4)


def matrix_to_pose(matrix: np.ndarray) -> np.ndarray:
    """(..., 4, 4) rigid transforms -> (..., 7) [x, y, z, qx, qy, qz, qw]."""
    matrix = np.asarray(matrix, dtype=np.float64)
    if matrix.shape[-2:] != (4, 4):
        raise ValueError(f"matrix: expected (..., 4, 4), got shape {matrix.shape}")
    flat = matrix.reshape(-1, 4, 4)  # (B, 4, 4)
    pose = np.concatenate([flat[:, :3, 3], Rotation.from_matrix(flat[:, :3, :3]).as_quat()], axis=1)
    return pose.reshape(*matrix.shape[:-2], 7)


def invert_transform(matrix: np.ndarray) -> np.ndarray:
    """(..., 4, 4) rigid transforms -> their inverses (R^T, -R^T t)."""
    matrix = np.asarray(matrix, dtype=np.float64)
    rotation_t = np.swapaxes(matrix[..., :3, :3], -1, -2)  # (..., 3, 3)
    inverse = np.zeros_like(matrix)
    inverse[..., :3, :3] = rotation_t
    inverse[..., :3, 3] = -np.einsum("...ij,...j->...i", rotation_t, matrix[..., :3, 3])
    inverse[..., 3, 3] = 1.0
    return inverse


def _apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(..., 4, 4) transforms applied to (..., M, 3) points."""
    return np.einsum("...ij,...mj->...mi", matrix[..., :3, :3], points) + matrix[..., None, :3, 3]


def estimate_camera_from_rigid_body(
    board_world: np.ndarray, head_pose: np.ndarray, board_camera: np.ndarray
) -> tuple[np.ndarray, float]:
    """Calibrate the camera against the headset's rigid body from V views of an M-marker board.

    board_world: (V, M, 3) markers seen by the mocap (world); head_pose: (V, 7) rigid-body poses (world);
    board_camera: (V, M, 3) the same markers located by the camera (camera frame).
    Returns T_cam_from_head (4, 4) with p_cam = T @ p_head, and the RMS residual in metres.
    """
    board_world, board_camera = np.asarray(board_world, np.float64), np.asarray(board_camera, np.float64)
    head_pose = np.asarray(head_pose, np.float64)
    if board_world.ndim != 3 or board_world.shape[2] != 3 or board_world.shape != board_camera.shape:
        raise ValueError(
            f"calibration: board_world {board_world.shape} and board_camera {board_camera.shape} "
            "must both be (V, M, 3)"
        )
    if head_pose.shape != (board_world.shape[0], 7):
        raise ValueError(f"calibration: head_pose must be ({board_world.shape[0]}, 7), got {head_pose.shape}")
    board_head = _apply(invert_transform(pose_to_matrix(head_pose)), board_world)  # (V, M, 3)
    src, dst = board_head.reshape(-1, 3), board_camera.reshape(-1, 3)  # (V*M, 3)
    rotation, translation, _ = umeyama(src, dst)
    residual = src @ rotation.T + translation - dst  # (V*M, 3)
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = rotation, translation
    return transform, float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))


def camera_from_world(T_cam_from_head: np.ndarray, head_pose: np.ndarray) -> np.ndarray:
    """(4, 4) calibration and (..., 7) head poses (world) -> (..., 4, 4) T_cam_from_world."""
    return np.asarray(T_cam_from_head, np.float64) @ invert_transform(pose_to_matrix(head_pose))
