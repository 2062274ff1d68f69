"""Figures and tables of the VTAO dataset (notebook 01_dataset): frames with tactile, retargeting,
sensor activation rates, object-state distributions, trajectory lengths, and replays in the RL env."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import h5py
import numpy as np
import pandas as pd

from vtao_lib.assets.hand_model import JOINT_NAMES, TACTILE_SENSORS, keypoints
from vtao_lib.config import Config
from vtao_lib.data.calibration import pose_to_matrix
from vtao_lib.data.capture import capture_bottles
from vtao_lib.data.capture_scene import CaptureScene
from vtao_lib.data.human_hand import bone_capsules
from vtao_lib.data.images import crop_and_resize
from vtao_lib.data.process import align, forearm_keypoints
from vtao_lib.data.raw_format import read_raw_trajectory
from vtao_lib.data.store import demo_name, open_h5
from vtao_lib.figures import new_figure, save_png

O_LABELS = (
    "x (m)",
    "y (m)",
    "z (m)",
    "rx (rad)",
    "ry (rad)",
    "rz (rad)",
    "width (m)",
    "height (m)",
    "depth (m)",
)
SENSOR_NAMES = tuple(name for name, _ in TACTILE_SENSORS)
_ACTIVE, _IDLE = np.array([255, 60, 40], np.uint8), np.array([40, 40, 40], np.uint8)


def _demos(h5: h5py.File) -> list[str]:
    return sorted(h5["data"], key=lambda name: int(name.split("_")[1]))


def tactile_strip(tactile: np.ndarray, width: int) -> np.ndarray:
    """(40,) binary -> (2 * cell, width, 3) uint8: the right hand's 20 sensors on top, the left's below."""
    cell = max(width // 20, 2)
    rows = np.where(tactile.reshape(2, 20, 1).astype(bool), _ACTIVE, _IDLE)  # (2, 20, 3)
    strip = np.repeat(np.repeat(rows, cell, axis=0), cell, axis=1)  # (2 cell, 20 cell, 3)
    out = np.zeros((2 * cell, width, 3), np.uint8)
    out[:, : strip.shape[1]] = strip[:, :width]
    return out


def frame_grid(
    dataset_path: str | os.PathLike,
    path: str | os.PathLike,
    provenance: Mapping,
    demos: int = 4,
    per_demo: int = 5,
) -> Path:
    """Frames of a few trajectories, each with its tactile readout (right hand above, left below)."""
    with open_h5(dataset_path) as h5:
        names = _demos(h5)[:demos]
        fig = new_figure((200 * per_demo, 230 * len(names)))
        for row, name in enumerate(names):
            group = h5["data"][name]
            n = group["rgb"].shape[0]
            for col, i in enumerate(np.linspace(0, n - 1, per_demo).astype(int)):
                image = group["rgb"][i]  # (S, S, 3)
                strip = tactile_strip(group["tactile"][i], image.shape[1])
                ax = fig.add_subplot(len(names), per_demo, row * per_demo + col + 1)
                ax.imshow(np.concatenate([image, strip], axis=0))
                ax.set_title(f"{name} t={group['timestamps'][i]:.1f} s", fontsize=8)
                ax.axis("off")
    fig.suptitle("Processed frames; tactile strip: right hand (top), left hand (bottom), red = contact")
    fig.tight_layout()
    return save_png(fig, path, provenance)


def _robot_renders(raw, joint_pos: np.ndarray, frames: np.ndarray, cfg: Config) -> tuple[np.ndarray, ...]:
    """Human frames (as processed) and the retargeted robot hands rendered from the same camera."""
    al = align(raw)
    m = al.mocap_index[frames]
    cap = cfg.dataset.capture
    bottle = capture_bottles(cap.bottle_seed, cap.bottle_count)[raw.bottle_id]
    scene = CaptureScene(bottle, cap.raw_width, cap.raw_height, raw.camera_K, "robot")
    try:
        robot = []
        for k, i in enumerate(frames):
            scene.pose_robot_hands(pose_to_matrix(raw.mocap_forearm_pose[m[k]]), joint_pos[i].reshape(2, 24))
            scene.pose_bottle(pose_to_matrix(raw.mocap_bottle_pose[m[k]]), raw.mocap_cap_angle[m[k]])
            robot.append(scene.render(np.linalg.inv(al.cam_from_world[i])))
    finally:
        scene.close()
    proc = cfg.dataset.processing
    human = crop_and_resize(raw.rgb_frames[al.keep][frames], proc.image_size, proc.crop_fraction)
    return human, crop_and_resize(np.stack(robot), proc.image_size, proc.crop_fraction), m


def retargeting_figure(
    cfg: Config,
    dataset_path: str | os.PathLike,
    raw_root: str | os.PathLike,
    path,
    provenance: Mapping,
    trajectory: int,
    n: int = 3,
) -> Path:
    """Per frame: the human hands, the retargeted robot hands from the same camera, and both skeletons."""
    raw = read_raw_trajectory(Path(raw_root) / f"traj_{trajectory:04d}")
    with open_h5(dataset_path) as h5:
        joint_pos = h5["data"][demo_name(trajectory)]["joint_pos"][:]  # (K, 48)
    frames = np.linspace(0.3 * len(joint_pos), len(joint_pos) - 1, n).astype(int)
    human, robot, m = _robot_renders(raw, joint_pos, frames, cfg)
    local = forearm_keypoints(
        raw.mocap_forearm_pose[m], raw.mocap_keypoints[m].astype(float)
    )  # (n, 2, 21, 3)
    fig = new_figure((4 * 220, n * 220))
    for row in range(n):
        for col, (image, title) in enumerate(
            ((human[row], "human (capture)"), (robot[row], "robot (retargeted)"))
        ):
            ax = fig.add_subplot(n, 4, 4 * row + col + 1)
            ax.imshow(image)
            ax.set_title(f"frame {frames[row]}: {title}", fontsize=8)
            ax.axis("off")
        for hand, side in enumerate(("right", "left")):
            ax = fig.add_subplot(n, 4, 4 * row + 3 + hand)
            robot_kp = keypoints(joint_pos[frames[row], 24 * hand : 24 * (hand + 1)], side)  # (21, 3)
            for kp, colour, label in (
                (local[row, hand], "tab:orange", "human"),
                (robot_kp, "tab:blue", "robot"),
            ):
                segments, _ = bone_capsules(kp)
                for a, b in segments[:15]:
                    ax.plot([a[0], b[0]], [a[2], b[2]], color=colour, lw=1.5)
                ax.plot([], [], color=colour, label=label)
            ax.set_aspect("equal")
            ax.set_title(f"{side} hand, forearm frame x-z (m)", fontsize=8)
            ax.tick_params(labelsize=6)
            if row == 0 and hand == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    return save_png(fig, path, provenance)


def tactile_rates(dataset_path: str | os.PathLike) -> pd.DataFrame:
    """Share of frames in which each of the 40 sensors reads 1 -> DataFrame (hand, sensor, rate)."""
    with open_h5(dataset_path) as h5:
        tactile = np.concatenate([h5["data"][n]["tactile"][:] for n in _demos(h5)])  # (N, 40)
    rates = tactile.mean(axis=0)
    return pd.DataFrame(
        {"hand": ["right"] * 20 + ["left"] * 20, "sensor": list(SENSOR_NAMES) * 2, "rate": rates}
    )


def tactile_rate_plot(rates: pd.DataFrame, path: str | os.PathLike, provenance: Mapping) -> Path:
    fig = new_figure((1000, 360))
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(20)
    for offset, hand in ((-0.2, "right"), (0.2, "left")):
        ax.bar(x + offset, rates[rates.hand == hand].rate, width=0.4, label=f"{hand} hand")
    ax.set_xticks(x, SENSOR_NAMES, rotation=60, fontsize=8)
    ax.set_ylabel("share of frames in contact")
    ax.legend()
    fig.tight_layout()
    return save_png(fig, path, provenance)


def object_states(dataset_path: str | os.PathLike) -> np.ndarray:
    with open_h5(dataset_path) as h5:
        return np.concatenate([h5["data"][n]["object_state"][:] for n in _demos(h5)])  # (N, 9)


def object_state_plot(states: np.ndarray, path: str | os.PathLike, provenance: Mapping) -> Path:
    """Histograms of the 9 components of O over all frames."""
    fig = new_figure((900, 620))
    for k, label in enumerate(O_LABELS):
        ax = fig.add_subplot(3, 3, k + 1)
        ax.hist(states[:, k], bins=40, color="tab:green")
        ax.set_title(label, fontsize=9)
        ax.tick_params(labelsize=7)
    fig.suptitle("Object state O: bottle pose in the camera frame (position, rotation vector) and size")
    fig.tight_layout()
    return save_png(fig, path, provenance)


def trajectory_table(dataset_path: str | os.PathLike) -> pd.DataFrame:
    """One row per trajectory: id, bottle, split, frames, seconds, cap angle, quality numbers."""
    rows = []
    with open_h5(dataset_path) as h5:
        valid = {name.decode() for name in h5["mask"]["valid"][:]}
        for name in _demos(h5):
            group = h5["data"][name]
            attrs = dict(group.attrs)
            rows.append(
                {
                    "demo": name,
                    "bottle_id": int(attrs["bottle_id"]),
                    "split": "valid" if name in valid else "train",
                    "frames": int(attrs["num_samples"]),
                    "seconds": float(group["timestamps"][-1]),
                    "cap_angle_rad": float(attrs.get("cap_angle_rad", np.nan)),
                    "retarget_median_mm": 1000 * float(attrs.get("retarget_residual_median_m", np.nan)),
                    "calibration_mm": 1000 * float(attrs.get("calibration_rms_m", np.nan)),
                }
            )
    return pd.DataFrame(rows)


def length_plot(table: pd.DataFrame, path: str | os.PathLike, provenance: Mapping) -> Path:
    fig = new_figure((900, 320))
    for k, (column, label) in enumerate(
        (("seconds", "trajectory length (s)"), ("cap_angle_rad", "cap turned (rad)"))
    ):
        ax = fig.add_subplot(1, 2, k + 1)
        ax.hist(table[column], bins=20, color="tab:purple")
        ax.set_xlabel(label)
        ax.set_ylabel("trajectories")
    fig.tight_layout()
    return save_png(fig, path, provenance)


def replay_in_env(cfg: Config, dataset_path: str | os.PathLike, trajectories: list[int]) -> pd.DataFrame:
    """Replay retargeted joint trajectories as absolute targets in the stage-1 env (bottle fixed).

    The env holds the right hand's base still, so the forearm turn of a human stroke is lost: only the
    fingers move. Informational: how far finger motion alone turns the cap.
    """
    from vtao_lib.sim.env import BimanualBottleCapEnv
    from vtao_lib.sim.targets import ACTUATED

    env = BimanualBottleCapEnv(stage=1, bottles="seen", obs_keys=("tactile",), config=cfg)
    stride = max(int(round(cfg.dataset.capture.rgb_hz / cfg.env.physics.control_hz)), 1)
    window = cfg.env.physics.finger_action_window
    rows = []
    try:
        with open_h5(dataset_path) as h5:
            for k in trajectories:
                q = h5["data"][demo_name(k)]["joint_pos"][::stride]  # (T, 48)
                bottle = env.bottle_ids[k % len(env.bottle_ids)]
                env.reset(seed=k, options={"bottle": bottle})
                homes = [env.scene.right.home, env.scene.left.home]
                info = {}
                for step in range(len(q)):
                    joints = [
                        (q[step, 24 * h : 24 * (h + 1)] - homes[h])[ACTUATED] / window for h in range(2)
                    ]
                    action = np.concatenate([*joints, np.zeros(6)]).astype(np.float32)
                    _, _, terminated, truncated, info = env.step(np.clip(action, -1, 1))
                    if terminated or truncated:
                        break
                summary = info.get("episode_summary", {})
                rows.append(
                    {
                        "demo": demo_name(k),
                        "env_bottle": bottle,
                        "steps": step + 1,
                        "cap_angle_rad": float(env.scene.cap_angle),
                        "past_4_rad": bool(env.scene.cap_angle > cfg.env.honesty.success_angle),
                        **{key: summary[key] for key in ("honest_success",) if key in summary},
                    }
                )
    finally:
        env.close()
    return pd.DataFrame(rows)


__all__ = [
    "JOINT_NAMES",
    "frame_grid",
    "length_plot",
    "object_state_plot",
    "object_states",
    "replay_in_env",
    "retargeting_figure",
    "tactile_rate_plot",
    "tactile_rates",
    "trajectory_table",
]
