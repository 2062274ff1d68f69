"""The synthetic human capture: a demonstration recorded as the paper's devices would record it.

Streams (``vtao_lib.data.raw_format`` documents the files):
- RGB from the ego-centric camera on the headset, ``rgb_hz``, rendered (human capsule hands or, with
  ``render_hands: robot``, the robot hands retargeted from the true keypoints);
- glove tactile voltages, ``tactile_hz``, 20 sensors per hand, from the press depth of each sensor site
  into the bottle: V = V_SAT (1 - exp(-depth / DEPTH_SCALE)) + baseline + noise;
- motion capture, ``mocap_hz``: 21 keypoints per hand, forearm, bottle and headset rigid bodies, the cap
  angle, with marker noise;
- a calibration record: board markers seen by the mocap (world) and located by the headset camera.

Every device samples on its own clock; the PC stamps each sample on arrival: true time + the stream's
latency + jitter (bounded to 0.4 of a period, so stamps stay in order), plus a PC epoch. The streams start
and stop at different moments around the video. One trajectory depends only on (seed, trajectory id).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import numpy as np

from vtao_lib.assets.bottles import Bottle, make_bottle_set
from vtao_lib.config import CaptureConfig
from vtao_lib.data.calibration import matrix_to_pose
from vtao_lib.data.capture_scene import CaptureScene, intrinsics
from vtao_lib.data.contact import bottle_cylinders, press_depth
from vtao_lib.data.demonstrator import Demonstration, demonstrate, look_at, rot_z, small_rotation
from vtao_lib.data.human_hand import HandProportions, bone_capsules, tactile_sites
from vtao_lib.data.raw_format import RawTrajectory, list_raw_trajectories, write_raw_trajectory
from vtao_lib.data.retarget import Retargeter
from vtao_lib.sim.camera import EYE, FOV_DEG

LATENCY = {"rgb": 0.045, "tactile": 0.008, "mocap": 0.004}  # s, device to PC, known from the rig
LEAD = {"rgb": 0.0, "tactile": 0.25, "mocap": 0.2}  # s a stream starts before the video and ends after it
V_SAT, DEPTH_SCALE, V_BASELINE, V_NOISE = 3.0, 0.001, 0.05, 0.02  # V, m, V, V (std)
V_MAX = 3.3  # V, the glove ADC's range
PERSONS = 8  # demonstrators; trajectory k is performed by person k % PERSONS
BOARD_ROWS, BOARD_COLS, BOARD_PITCH = 3, 4, 0.04  # calibration board marker grid, m
RENDER_PROGRESS_EVERY = 100  # frames


def _seed(*words: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([int(w) for w in words])


def headset_calibration(seed: int) -> np.ndarray:
    """(4, 4) the true camera-from-headset-rigid-body transform of the rig (what calibration estimates)."""
    rng = np.random.default_rng(_seed(seed, 1, 0))
    out = np.eye(4)
    out[:3, :3] = small_rotation(rng.normal(0.0, 0.05, (1, 3)))[0]
    out[:3, 3] = np.array([0.0, 0.06, 0.02]) + rng.normal(0.0, 0.01, 3)  # rigid body above, behind
    return out


@functools.cache
def capture_bottles(seed: int, count: int) -> tuple[Bottle, ...]:
    return tuple(make_bottle_set(seed, count))


def stream_times(
    rng: np.random.Generator, name: str, hz: float, duration: float, jitter: float, epoch: float
) -> tuple[np.ndarray, np.ndarray]:
    """True sample times (N,) and their PC receive stamps (N,) of one stream."""
    true = np.arange(-LEAD[name], duration + LEAD[name], 1.0 / hz)
    bound = 0.4 / hz
    noise = np.clip(rng.normal(0.0, jitter, true.shape), -bound, bound)
    return true, epoch + true + LATENCY[name] + noise


def glove_volts(demo: Demonstration, t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(N,) true times -> (N, 40) float32 volts, right hand then left hand, TACTILE_SENSORS order."""
    keypoints = demo.keypoints(t)  # (N, 2, 21, 3) world
    to_bottle = np.linalg.inv(demo.bottle_frames(t))  # (N, 4, 4)
    cyl = bottle_cylinders(demo.bottle)
    depth = []
    for hand, side in enumerate(("right", "left")):
        centres, radii = tactile_sites(keypoints[:, hand], side)  # (N, 20, 3)
        local = np.einsum("nij,nkj->nki", to_bottle[:, :3, :3], centres) + to_bottle[:, None, :3, 3]
        depth.append(press_depth(local, radii, cyl))
    depth = np.concatenate(depth, axis=1)  # (N, 40)
    volts = V_SAT * (1.0 - np.exp(-depth / DEPTH_SCALE)) + V_BASELINE + rng.normal(0.0, V_NOISE, depth.shape)
    return np.clip(volts, 0.0, V_MAX).astype(np.float32)


def mocap_record(demo: Demonstration, t: np.ndarray, rng, cam_from_head: np.ndarray, noise: float) -> dict:
    """Arrays of the mocap stream at true times t (N,): keypoints and rigid-body poses, with marker noise."""
    keypoints = demo.keypoints(t) + rng.normal(0.0, noise, (len(t), 2, 21, 3))  # (N, 2, 21, 3)
    head = demo.camera_frames(t) @ cam_from_head  # (N, 4, 4) world frame of the headset rigid body
    return {
        "keypoints": keypoints.astype(np.float32),
        "forearm_pose": matrix_to_pose(demo.forearm_frames(t)),
        "bottle_pose": matrix_to_pose(demo.bottle_frames(t)),
        "cap_angle": demo.cap_angles(t),
        "head_pose": matrix_to_pose(head),
    }


def calibration_record(cfg: CaptureConfig, rng, cam_from_head: np.ndarray) -> dict:
    """Board markers seen by the mocap (world) and by the camera (its frame), one row per headset pose."""
    gx, gy = np.meshgrid(np.arange(BOARD_COLS) * BOARD_PITCH, np.arange(BOARD_ROWS) * BOARD_PITCH)
    grid = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)  # (M, 3)
    grid -= grid.mean(axis=0)
    yaw = rng.uniform(-0.5, 0.5)
    board = grid @ rot_z(np.array(yaw)).T + np.array([0.05, -0.05, 0.001])  # (M, 3) world, on the table
    views = cfg.calibration_views
    eyes = EYE + rng.uniform(-0.04, 0.04, (views, 3))
    cams = look_at(eyes, board.mean(axis=0) + rng.uniform(-0.03, 0.03, (views, 3)))  # (V, 4, 4)
    to_cam = np.linalg.inv(cams)
    seen = np.einsum("vij,mj->vmi", to_cam[:, :3, :3], board) + to_cam[:, None, :3, 3]  # (V, M, 3)
    return {
        "board_world": board[None] + rng.normal(0.0, cfg.marker_noise, (views, len(board), 3)),
        "head_pose": matrix_to_pose(cams @ cam_from_head),
        "board_camera": seen + rng.normal(0.0, cfg.detection_noise, seen.shape),
    }


def render_frames(
    demo: Demonstration, t: np.ndarray, cfg: CaptureConfig, progress: Callable[[int, int], None] | None
) -> np.ndarray:
    """(N,) true times -> (N, H, W, 3) uint8 ego-centric frames."""
    K = intrinsics(cfg.raw_width, cfg.raw_height, FOV_DEG)
    scene = CaptureScene(demo.bottle, cfg.raw_width, cfg.raw_height, K, cfg.render_hands)
    try:
        keypoints = demo.keypoints(t)  # (N, 2, 21, 3)
        cameras, bottles, caps = demo.camera_frames(t), demo.bottle_frames(t), demo.cap_angles(t)
        if cfg.render_hands == "human":
            segments, radii = bone_capsules(keypoints)  # (N, 2, S, 2, 3), (S,)
            lengths = np.linalg.norm(segments[0, :, :, 1] - segments[0, :, :, 0], axis=-1)  # (2, S)
            scene.set_capsule_hands(list(lengths), radii)
        else:
            frames = demo.forearm_frames(t)  # (N, 2, 4, 4)
            local = np.einsum("nhji,nhkj->nhki", frames[..., :3, :3], keypoints - frames[..., None, :3, 3])
            robot_q = np.stack(
                [Retargeter(side).retarget_sequence(local[:, h]) for h, side in enumerate(("right", "left"))],
                axis=1,
            )  # (N, 2, 24)
        out = np.zeros((len(t), cfg.raw_height, cfg.raw_width, 3), dtype=np.uint8)
        for i in range(len(t)):
            if cfg.render_hands == "human":
                scene.pose_capsules(segments[i])
            else:
                scene.pose_robot_hands(frames[i], robot_q[i])
            scene.pose_bottle(bottles[i], caps[i])
            out[i] = scene.render(cameras[i])
            if progress is not None and (i + 1) % RENDER_PROGRESS_EVERY == 0:
                progress(i + 1, len(t))
        return out
    finally:
        scene.close()


def draw_duration(cfg: CaptureConfig, rng: np.random.Generator) -> float:
    """A demonstration's length: min + (max - min) Beta(2, b), b set so that the mean is mean_duration.

    Short demonstrations are the common case (the paper: 6-17 s, 61,684 frames from 216, a 9.5 s mean).
    """
    span = cfg.max_duration - cfg.min_duration
    if span <= 0.0:
        return cfg.min_duration
    share = min(max((cfg.mean_duration - cfg.min_duration) / span, 1e-3), 1.0 - 1e-3)  # a / (a + b)
    return float(cfg.min_duration + span * rng.beta(2.0, 2.0 * (1.0 - share) / share))


def draw_demonstration(
    cfg: CaptureConfig, seed: int, trajectory: int
) -> tuple[Demonstration, np.random.Generator]:
    """The demonstration of ``trajectory`` and the generator the capture then draws its noise from."""
    rng = np.random.default_rng(_seed(seed, 0, trajectory))
    person = trajectory % PERSONS
    proportions = HandProportions.sample(np.random.default_rng(_seed(seed, 2, person)))
    bottle_id = trajectory % cfg.bottle_count
    bottle = capture_bottles(cfg.bottle_seed, cfg.bottle_count)[bottle_id]
    duration = draw_duration(cfg, rng)
    return demonstrate(trajectory, bottle_id, bottle, proportions, duration, rng, cfg), rng


def capture_trajectory(
    cfg: CaptureConfig, seed: int, trajectory: int, progress: Callable[[int, int], None] | None = None
) -> RawTrajectory:
    """Capture trajectory ``trajectory``: a function of (seed, trajectory) and the capture settings only."""
    demo, rng = draw_demonstration(cfg, seed, trajectory)
    duration = demo.duration
    cam_from_head = headset_calibration(seed)
    epoch = 1000.0 + 100.0 * trajectory  # s, the PC clock at the video's first frame
    hz = {"rgb": cfg.rgb_hz, "tactile": cfg.tactile_hz, "mocap": cfg.mocap_hz}
    times = {n: stream_times(rng, n, hz[n], duration, cfg.timestamp_jitter, epoch) for n in hz}
    mocap = mocap_record(demo, times["mocap"][0], rng, cam_from_head, cfg.marker_noise)
    calibration = calibration_record(cfg, rng, cam_from_head)
    volts = glove_volts(demo, times["tactile"][0], rng)
    frames = render_frames(demo, times["rgb"][0], cfg, progress)
    return RawTrajectory(
        trajectory=trajectory,
        bottle_id=demo.bottle_id,
        bottle_size=np.asarray(demo.bottle.size, dtype=float),
        person_seed=trajectory % PERSONS,
        streams={n: {"hz": float(hz[n]), "latency": LATENCY[n]} for n in hz},
        camera_K=intrinsics(cfg.raw_width, cfg.raw_height, FOV_DEG),
        rgb_t=times["rgb"][1],
        rgb_frames=frames,
        tactile_t=times["tactile"][1],
        tactile_volts=volts,
        mocap_t=times["mocap"][1],
        mocap_keypoints=mocap["keypoints"],
        mocap_forearm_pose=mocap["forearm_pose"],
        mocap_bottle_pose=mocap["bottle_pose"],
        mocap_cap_angle=mocap["cap_angle"],
        mocap_head_pose=mocap["head_pose"],
        calibration_board_world=calibration["board_world"],
        calibration_head_pose=calibration["head_pose"],
        calibration_board_camera=calibration["board_camera"],
        demonstration={**demo.info, "duration": duration, "bottle": demo.bottle.name,
                       "cam_from_head": cam_from_head.tolist()},
    )  # fmt: skip


def capture_shard(
    cfg: CaptureConfig, seed: int, trajectories: list[int], out_root: str | Path, log=print
) -> list[Path]:
    """Capture and write the given trajectories under out_root; complete ones already there are kept."""
    done = {p.name for p in list_raw_trajectories(out_root)} if Path(out_root).exists() else set()
    paths = []
    for k in trajectories:
        name = f"traj_{k:04d}"
        if name in done:
            log(f"{name}: already captured, kept")
            paths.append(Path(out_root) / name)
            continue
        raw = capture_trajectory(cfg, seed, k, lambda i, n, name=name: log(f"{name}: rendered {i}/{n}"))
        paths.append(write_raw_trajectory(out_root, raw))
        log(f"{name}: {len(raw.rgb_t)} frames, {raw.demonstration['strokes']} strokes written")
    return paths
