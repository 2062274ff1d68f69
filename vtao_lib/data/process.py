"""The paper's processing of one raw trajectory into dataset frames (Method A, data alignment).

1. Synchronise tactile and mocap to the visual frames: each stream's receive stamps minus its latency,
   the nearest sample per frame; frames a stream does not cover are dropped (``sync.synchronise``).
2. Calibrate the camera against the headset's rigid body from the calibration record (Kabsch) and map
   the bottle pose and the hand keypoints into the camera frame of each frame.
3. Crop and resize the RGB frames; binarise the tactile voltages at lambda volts.
4. Retarget each hand's keypoints (in its forearm frame) onto the robot hand: 24 joints per hand.
5. Object state O: bottle position and rotation vector in the camera frame, then width, height, depth.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from vtao_lib.config import ProcessingConfig
from vtao_lib.data.calibration import camera_from_world, estimate_camera_from_rigid_body, pose_to_matrix
from vtao_lib.data.images import crop_and_resize
from vtao_lib.data.raw_format import RawDataError, RawTrajectory, read_raw_trajectory
from vtao_lib.data.retarget import Retargeter, vector_residuals
from vtao_lib.data.sync import synchronise
from vtao_lib.data.tactile import binarise

MAX_GAP_PERIODS = 1.5  # a frame needs a sample of every stream within this many of its periods
MAX_CALIBRATION_RMS = 0.01  # m; a worse calibration record is refused


def transform_points(frames: np.ndarray, points: np.ndarray) -> np.ndarray:
    """frames (N, 4, 4) applied to points (N, ..., 3) -> (N, ..., 3)."""
    flat = points.reshape(len(points), -1, 3)  # (N, P, 3)
    out = np.einsum("nij,npj->npi", frames[:, :3, :3], flat) + frames[:, None, :3, 3]
    return out.reshape(points.shape)


def object_state(cam_from_world: np.ndarray, bottle_pose: np.ndarray, size: np.ndarray) -> np.ndarray:
    """(N, 4, 4) and (N, 7) bottle poses (world), size (3,) -> (N, 9) O in the camera frame."""
    bottle_in_cam = cam_from_world @ pose_to_matrix(bottle_pose)  # (N, 4, 4)
    rotvec = Rotation.from_matrix(bottle_in_cam[:, :3, :3]).as_rotvec()  # (N, 3)
    return np.concatenate([bottle_in_cam[:, :3, 3], rotvec, np.broadcast_to(size, (len(rotvec), 3))], axis=1)


def forearm_keypoints(forearm_pose: np.ndarray, keypoints: np.ndarray) -> np.ndarray:
    """(N, 2, 7) forearm poses, (N, 2, 21, 3) world keypoints -> (N, 2, 21, 3) in each forearm's frame."""
    to_forearm = np.linalg.inv(pose_to_matrix(forearm_pose))  # (N, 2, 4, 4)
    return np.einsum("nhij,nhkj->nhki", to_forearm[..., :3, :3], keypoints) + to_forearm[..., None, :3, 3]


def retarget_hands(local: np.ndarray, cfg: ProcessingConfig) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2, 21, 3) forearm-frame keypoints -> joint_pos (N, 48) right then left, residuals (N, 2, 20) m."""
    joints, residuals = [], []
    for hand, side in enumerate(("right", "left")):
        retargeter = Retargeter(
            side, cfg.retarget_vector_scale, cfg.retarget_smoothness, cfg.retarget_max_iterations
        )
        q = retargeter.retarget_sequence(local[:, hand])  # (N, 24)
        joints.append(q)
        residuals.append(
            [
                vector_residuals(qi, kp, side, cfg.retarget_vector_scale)
                for qi, kp in zip(q, local[:, hand], strict=True)
            ]
        )
    return np.concatenate(joints, axis=1), np.stack([np.asarray(r) for r in residuals], axis=1)


@dataclass(frozen=True)
class Alignment:
    """How the streams of one raw trajectory line up with its K kept visual frames."""

    keep: np.ndarray  # (M,) bool, visual frames every stream covers
    frame_t: np.ndarray  # (K,) capture times of the kept frames, s
    tactile_index: np.ndarray  # (K,) nearest tactile sample
    mocap_index: np.ndarray  # (K,) nearest mocap sample
    cam_from_head: np.ndarray  # (4, 4) the calibration
    calibration_rms: float  # m
    cam_from_world: np.ndarray  # (K, 4, 4)


def align(raw: RawTrajectory) -> Alignment:
    """Synchronise the streams to the visual frames and calibrate the camera (steps 1 and 2)."""
    where = f"traj_{raw.trajectory:04d}"
    lat = {name: info["latency"] for name, info in raw.streams.items()}
    hz = {name: info["hz"] for name, info in raw.streams.items()}
    visual_t = raw.rgb_t - lat["rgb"]  # (M,) capture times
    keep, idx = synchronise(
        visual_t,
        {"tactile": (raw.tactile_t, lat["tactile"]), "mocap": (raw.mocap_t, lat["mocap"])},
        {name: MAX_GAP_PERIODS / hz[name] for name in ("tactile", "mocap")},
    )
    if keep.sum() < 2:
        raise RawDataError(f"{where}: rgb: fewer than 2 frames are covered by the tactile and mocap streams")
    cam_from_head, rms = estimate_camera_from_rigid_body(
        raw.calibration_board_world, raw.calibration_head_pose, raw.calibration_board_camera
    )
    if rms > MAX_CALIBRATION_RMS:
        raise RawDataError(f"{where}: calibration: rms error {rms * 1000:.1f} mm, expected at most 10 mm")
    cam_from_world = camera_from_world(cam_from_head, raw.mocap_head_pose[idx["mocap"]])  # (K, 4, 4)
    return Alignment(
        keep, visual_t[keep], idx["tactile"], idx["mocap"], cam_from_head, float(rms), cam_from_world
    )


def process_trajectory(raw: RawTrajectory, cfg: ProcessingConfig) -> dict:
    """One raw trajectory -> a demo dict for ``store.write_shard`` (and quality numbers in ``attrs``)."""
    al = align(raw)
    m = al.mocap_index
    keypoints = raw.mocap_keypoints[m].astype(np.float64)  # (K, 2, 21, 3) world
    joint_pos, residuals = retarget_hands(forearm_keypoints(raw.mocap_forearm_pose[m], keypoints), cfg)
    return {
        "trajectory": raw.trajectory,
        "bottle_id": raw.bottle_id,
        "rgb": crop_and_resize(raw.rgb_frames[al.keep], cfg.image_size, cfg.crop_fraction),
        "tactile": binarise(raw.tactile_volts[al.tactile_index], cfg.tactile_threshold_volts),
        "joint_pos": joint_pos,
        "object_state": object_state(al.cam_from_world, raw.mocap_bottle_pose[m], raw.bottle_size),
        "timestamps": al.frame_t - al.frame_t[0],
        "hand_keypoints": transform_points(al.cam_from_world, keypoints),
        "attrs": {
            "raw_frames": len(al.keep),
            "dropped_frames": int((~al.keep).sum()),
            "calibration_rms_m": al.calibration_rms,
            "retarget_residual_median_m": float(np.median(residuals)),
            "retarget_residual_p90_m": float(np.percentile(residuals, 90)),
            "cap_angle_rad": float(raw.mocap_cap_angle[m][-1] - raw.mocap_cap_angle[m][0]),
        },
    }


def process_paths(paths: list[Path], cfg: ProcessingConfig, log=print) -> list[dict]:
    """Read and process raw trajectories; errors name the trajectory and the stream."""
    demos = []
    for path in paths:
        demo = process_trajectory(read_raw_trajectory(path), cfg)
        a = demo["attrs"]
        log(
            f"{Path(path).name}: {len(demo['timestamps'])} frames ({a['dropped_frames']} dropped), "
            f"calibration {a['calibration_rms_m'] * 1000:.2f} mm, "
            f"retargeting residual median {a['retarget_residual_median_m'] * 1000:.1f} mm"
        )
        demos.append(demo)
    return demos
