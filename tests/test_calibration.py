"""Rigid transforms and the head camera calibration against transforms built by hand."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vtao_lib.data.calibration import (
    camera_from_world,
    estimate_camera_from_rigid_body,
    invert_transform,
    matrix_to_pose,
    pose_to_matrix,
    umeyama,
)

# The camera sits 3 cm right, 2 cm below and 5 cm before the headset's rigid-body origin, tilted 20 deg.
R_TRUE = Rotation.from_euler("xyz", [20.0, -5.0, 90.0], degrees=True)
T_TRUE = np.array([0.03, -0.02, 0.05])


def _board_world() -> np.ndarray:
    """(9, 3) a 3x3 marker grid, 4 cm pitch, tilted on the table at (0.3, 0, 0.1)."""
    grid = np.array([[x, y, 0.0] for x in (-0.04, 0.0, 0.04) for y in (-0.04, 0.0, 0.04)])
    return Rotation.from_euler("x", 30, degrees=True).apply(grid) + [0.3, 0.0, 0.1]


def _views(n_views: int, rng: np.random.Generator):
    """board_world (V, 9, 3), head_pose (V, 7), board_camera (V, 9, 3) computed with scipy directly."""
    board = _board_world()
    head_rot = Rotation.from_euler("xyz", rng.uniform(-25, 25, (n_views, 3)), degrees=True)
    head_pos = rng.uniform(-0.1, 0.1, (n_views, 3)) + [-0.3, 0.0, 0.45]
    head_pose = np.concatenate([head_pos, head_rot.as_quat()], axis=1)
    board_camera = np.stack(
        [R_TRUE.apply(head_rot[v].inv().apply(board - head_pos[v])) + T_TRUE for v in range(n_views)]
    )
    return np.repeat(board[None], n_views, axis=0), head_pose, board_camera


def _rotation_error_deg(rotation: np.ndarray) -> float:
    return float(np.degrees((Rotation.from_matrix(rotation) * R_TRUE.inv()).magnitude()))


def test_umeyama_recovers_a_similarity_and_a_rigid_transform():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(20, 3))
    rotation, translation, scale = umeyama(src, 1.7 * R_TRUE.apply(src) + T_TRUE, with_scale=True)
    assert np.allclose(rotation, R_TRUE.as_matrix()) and np.allclose(translation, T_TRUE)
    assert scale == pytest.approx(1.7)
    rotation, translation, scale = umeyama(src, R_TRUE.apply(src) + T_TRUE)
    assert np.allclose(rotation, R_TRUE.as_matrix()) and np.allclose(translation, T_TRUE) and scale == 1.0


def test_umeyama_never_returns_a_reflection():
    src = np.random.default_rng(1).normal(size=(10, 3))
    rotation, _, _ = umeyama(src, src * [1.0, 1.0, -1.0])  # the best orthogonal fit is a mirror
    assert np.linalg.det(rotation) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("src", "dst", "message"),
    [
        (np.eye(3)[:2], np.eye(3)[:2], "at least 3"),
        (np.eye(3), np.eye(4)[:, :3], "differ"),
        (np.outer(np.arange(5.0), [1.0, 2.0, 3.0]), np.outer(np.arange(5.0), [1.0, 2.0, 3.0]), "collinear"),
    ],
)
def test_umeyama_rejects_bad_input(src, dst, message):
    with pytest.raises(ValueError, match=message):
        umeyama(src, dst)


def test_pose_matrix_round_trip_and_inverse():
    quarter_turn_z = [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)]
    matrix = pose_to_matrix(np.array([1.0, 2.0, 3.0, *quarter_turn_z]))
    assert np.allclose(matrix @ [1.0, 0.0, 0.0, 1.0], [1.0, 3.0, 3.0, 1.0])  # x -> y, then shifted
    poses = np.concatenate(
        [np.ones((2, 3, 3)), Rotation.random(6, random_state=2).as_quat().reshape(2, 3, 4)], -1
    )
    matrices = pose_to_matrix(poses)  # (2, 3, 4, 4)
    assert matrices.shape == (2, 3, 4, 4)
    assert np.allclose(pose_to_matrix(matrix_to_pose(matrices)), matrices)
    assert np.allclose(matrices @ invert_transform(matrices), np.eye(4))


def test_calibration_is_exact_without_noise():
    transform, rms = estimate_camera_from_rigid_body(*_views(6, np.random.default_rng(3)))
    assert np.allclose(transform[:3, :3], R_TRUE.as_matrix(), atol=1e-9)
    assert np.allclose(transform[:3, 3], T_TRUE, atol=1e-9) and rms < 1e-9


def test_calibration_with_half_millimetre_noise():
    rng = np.random.default_rng(4)
    board_world, head_pose, board_camera = _views(6, rng)
    board_camera = board_camera + rng.normal(scale=0.0005, size=board_camera.shape)
    transform, rms = estimate_camera_from_rigid_body(board_world, head_pose, board_camera)
    assert _rotation_error_deg(transform[:3, :3]) < 0.5
    assert np.linalg.norm(transform[:3, 3] - T_TRUE) < 0.002
    assert 0.0002 < rms < 0.002  # about sqrt(3) * 0.5 mm


def test_camera_from_world_maps_world_points_into_the_camera():
    board_world, head_pose, board_camera = _views(3, np.random.default_rng(5))
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = R_TRUE.as_matrix(), T_TRUE
    cam_from_world = camera_from_world(transform, head_pose)  # (3, 4, 4)
    mapped = (
        np.einsum("vij,vmj->vmi", cam_from_world[:, :3, :3], board_world) + cam_from_world[:, None, :3, 3]
    )
    assert np.allclose(mapped, board_camera)
