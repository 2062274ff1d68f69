"""A procedural human demonstrator of bimanual bottle-cap unscrewing: the motion a motion capture records.

One demonstration, drawn from a seed: the bottle stands on the table at the origin (as in the RL scene);
the left hand reaches the body from the +y side and closes around it; the right hand comes down over the
cap, fingers first (as the RL right hand holds it), and unscrews it in repeated grasp-turn-release cycles:
close the fingers on the cap, turn the forearm about the cap's axis, open, turn back. The bottle shifts
and tilts a little while the hands hold it.

What a person varies from one capture to the next varies here, within the capture config's ranges: where
the bottle stands on the table; how far the left hand lifts and tilts it while the cap is turned (set down
again at the end); where the head starts and how far it is turned off the work. The head, wearing the
camera, then turns toward the work (the cap, drawn toward the hands while they reach) with a first-order
lag, stops a share short of it (the eyes take the rest of a gaze shift), leans with the reach, and sways.
A round bottle's yaw is not observable, so its frame keeps the world's yaw, as in RL.

Each finger closes until its glove sensors press a chosen depth into the bottle (solved per grasp against
the bottle's collision cylinders), so tactile contact is geometry, not a label. The cap turns with the
hand while the fingers hold it, less a small slip; its angle and the bottle's pose are known exactly.

Poses of the hands are kept in the bottle's "grip frame" (its position and tilt, world yaw), which the
hands follow when the bottle moves; the bottle frame adds its yaw about its own axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vtao_lib.assets.bottles import Bottle
from vtao_lib.config import CaptureConfig
from vtao_lib.data.contact import bottle_cylinders, press_depth
from vtao_lib.data.human_hand import (
    HUMAN_JOINT_LIMITS,
    HUMAN_JOINT_NAMES,
    HandProportions,
    bone_capsules,
    human_keypoints,
    tactile_sites,
)
from vtao_lib.data.trajectory import Channel, PoseChannel
from vtao_lib.sim.camera import EYE, TARGET, UP
from vtao_lib.sim.pregrasp import LEFT_HAND_ROTATION, RIGHT_HAND_ROTATION

DIGIT_SITES = (slice(5, 8), slice(8, 11), slice(11, 14), slice(14, 17), slice(17, 20))  # th, ff, mf, rf, lf
RELAXED_CURL = 0.12  # curl of an open, relaxed hand
_CURL_SCAN = np.linspace(0.0, 1.0, 26)  # (26,) first-contact scan of the grasp solver
_BISECTIONS = 10


def grip_posture(curls: np.ndarray, spread: float, side: str = "right") -> np.ndarray:
    """(..., 5) curls in [0, 1] of th, ff, mf, rf, lf -> (..., 22) human joint angles (clipped to limits).

    A curl closes every joint of a digit together (a power grasp's synergy); ``spread`` (rad) fans the
    fingers' MCP abduction. The side only matters through the limits, which are the same on both.
    """
    c = np.asarray(curls, dtype=float)  # (..., 5)
    q = np.zeros(c.shape[:-1] + (len(HUMAN_JOINT_NAMES),))  # (..., 22)
    index = {name: i for i, name in enumerate(HUMAN_JOINT_NAMES)}
    th = c[..., 0]
    q[..., index["TH_CMC_ABD"]] = 0.25 + 0.55 * th
    q[..., index["TH_CMC_FLEX"]] = 0.05 + 0.6 * th
    q[..., index["TH_MCP"]] = 0.8 * th
    q[..., index["TH_IP"]] = 1.0 * th
    for k, digit in enumerate(("FF", "MF", "RF", "LF"), start=1):
        q[..., index[f"{digit}_MCP_ABD"]] = spread * (1.5 - (k - 1))
        q[..., index[f"{digit}_MCP"]] = 1.35 * c[..., k]
        q[..., index[f"{digit}_PIP"]] = 1.6 * c[..., k]
        q[..., index[f"{digit}_DIP"]] = 1.1 * c[..., k]
    return np.clip(q, HUMAN_JOINT_LIMITS[:, 0], HUMAN_JOINT_LIMITS[:, 1])


def _digit_depth(
    curls: np.ndarray, spread: float, side: str, proportions: HandProportions, frame: np.ndarray, cyl
) -> np.ndarray:
    """Deepest press of each digit's sensors into the bottle: curls (N, 5) -> (N, 5) m."""
    kp = human_keypoints(grip_posture(curls, spread), side, proportions)  # (N, 21, 3) forearm frame
    kp_bottle = kp @ frame[:3, :3].T + frame[:3, 3]
    centres, radii = tactile_sites(kp_bottle, side)  # (N, 20, 3)
    depth = press_depth(centres, radii, cyl)  # (N, 20)
    return np.stack([depth[:, s].max(axis=1) for s in DIGIT_SITES], axis=1)


def solve_grasp(
    frame: np.ndarray,
    bottle: Bottle,
    side: str,
    proportions: HandProportions,
    spread: float,
    press: float,
    max_curl: np.ndarray,
) -> np.ndarray:
    """Per digit, the curl at which its sensors first press ``press`` m into the bottle -> (5,).

    frame: (4, 4) forearm pose in the bottle frame. A digit that never presses that far stays at its
    ``max_curl`` (5,); a digit already pressing at curl 0 stays open.
    """
    cyl = bottle_cylinders(bottle)
    scan = np.repeat(_CURL_SCAN[:, None], 5, axis=1)  # (26, 5)
    depth = _digit_depth(scan, spread, side, proportions, frame, cyl)  # (26, 5)
    hit = depth >= press
    first = np.where(hit.any(axis=0), hit.argmax(axis=0), -1)  # (5,)
    lo = np.where(first > 0, _CURL_SCAN[np.maximum(first - 1, 0)], 0.0)
    hi = np.where(first > 0, _CURL_SCAN[np.maximum(first, 0)], 0.0)
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        pressed = _digit_depth(mid[None], spread, side, proportions, frame, cyl)[0] >= press
        hi, lo = np.where(pressed, mid, hi), np.where(pressed, lo, mid)
    return np.where(first < 0, max_curl, np.minimum(hi, max_curl))


def _frame(rotation: np.ndarray, position) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, position
    return out


def rot_z(angle: np.ndarray) -> np.ndarray:
    """(N,) -> (N, 3, 3) rotations about +z."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(np.shape(angle) + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1], out[..., 2, 2] = c, -s, s, c, 1.0
    return out


def small_rotation(rotvec: np.ndarray) -> np.ndarray:
    """(N, 3) rotation vectors -> (N, 3, 3) (Rodrigues)."""
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)  # (N, 1)
    axis = rotvec / np.where(angle > 0, angle, 1.0)
    k = np.zeros(rotvec.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -axis[..., 2], axis[..., 1], -axis[..., 0]
    k = k - np.swapaxes(k, -1, -2)
    a = angle[..., None]
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * (k @ k)


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(N, 3) eyes and targets -> (N, 4, 4) camera frames, OpenCV axes (x right, y down, z forward)."""
    forward = target - eye
    forward /= np.linalg.norm(forward, axis=-1, keepdims=True)
    right = np.cross(forward, UP)
    right /= np.linalg.norm(right, axis=-1, keepdims=True)
    down = np.cross(forward, right)
    out = np.zeros(eye.shape[:-1] + (4, 4))
    out[..., :3, :3] = np.stack([right, down, forward], axis=-1)
    out[..., :3, 3], out[..., 3, 3] = eye, 1.0
    return out


@dataclass(frozen=True)
class Sway:
    """A smooth random motion: a sum of sinusoids per axis, amplitude ``amplitude`` (m or rad) at most."""

    amplitude: np.ndarray  # (3,)
    freq: np.ndarray  # (3, K) Hz
    phase: np.ndarray  # (3, K) rad

    @classmethod
    def draw(cls, rng: np.random.Generator, amplitude, f_lo: float, f_hi: float, k: int = 3) -> Sway:
        return cls(
            np.broadcast_to(np.asarray(amplitude, dtype=float), (3,)).copy(),
            rng.uniform(f_lo, f_hi, (3, k)),
            rng.uniform(0.0, 2 * np.pi, (3, k)),
        )

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 3)."""
        waves = np.sin(2 * np.pi * self.freq[None] * t[:, None, None] + self.phase[None])  # (N, 3, K)
        return self.amplitude * waves.mean(axis=-1)


@dataclass
class Demonstration:
    """One demonstration as continuous functions of time (s): what the motion capture and glove see."""

    trajectory: int
    bottle_id: int
    bottle: Bottle
    proportions: HandProportions
    duration: float
    bottle_position: np.ndarray  # (3,) world, on the table
    bottle_yaw: float
    bottle_sway: Sway  # shift (m) of the grip frame while held
    bottle_tilt: Sway  # tilt (rad, x and y used) while held
    hold: Channel  # (1,) 0 before the left hand holds the bottle, 1 while it does
    lift: Channel  # (1,) 0 on the table, 1 lifted by ``lift_height`` and tilted by ``lift_tilt``
    lift_height: float  # m
    lift_tilt: np.ndarray  # (3,) rotation vector (rad) about a horizontal axis
    grasp_centre: np.ndarray  # (3,) mean of the two forearm grasp origins, grip frame
    head_offset: np.ndarray  # (3,) m, the head's start off the seated pose
    head_turn: np.ndarray  # (2,) rad, yaw and pitch of the start off the work
    head_settle_time: float  # s
    head_residual: float  # share of head_turn kept after the head settles
    head_follow: float  # share of the work point's motion the head position follows
    head_sway: Sway
    gaze_sway: Sway
    hand_poses: tuple[PoseChannel, PoseChannel]  # right, left forearm frames in the grip frame
    turn: Channel  # (1,) rad, the right hand's rotation about the cap axis
    cap: Channel  # (1,) rad, the cap's angle relative to the bottle
    curls: tuple[Channel, Channel]  # (5,) per hand
    spreads: tuple[float, float]
    info: dict = field(default_factory=dict)

    def grip_frames(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 4, 4) world frame at the bottle's base, tilted with it, without its yaw."""
        held, lift = self.hold(t), self.lift(t)  # (N, 1), (N, 1)
        out = np.zeros((len(t), 4, 4))
        tilt = held * self.bottle_tilt(t) * np.array([1.0, 1.0, 0.0]) + lift * self.lift_tilt  # (N, 3)
        out[:, :3, :3] = small_rotation(tilt)
        shift = held * self.bottle_sway(t) * np.array([1.0, 1.0, 0.0]) + lift * np.array(
            [0, 0, self.lift_height]
        )
        out[:, :3, 3], out[:, 3, 3] = self.bottle_position + shift, 1.0
        return out

    def bottle_frames(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 4, 4) world frames of the bottle."""
        return self.grip_frames(t) @ _frame(rot_z(self.bottle_yaw), np.zeros(3))

    def cap_angles(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N,) rad."""
        return self.cap(t)[:, 0]

    def forearm_frames(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 2, 4, 4) world frames of the right and left forearms."""
        grip = self.grip_frames(t)  # (N, 4, 4)
        turn = np.zeros((len(t), 4, 4))
        turn[:, :3, :3], turn[:, 3, 3] = rot_z(self.turn(t)[:, 0]), 1.0
        right = grip @ turn @ self.hand_poses[0](t)
        left = grip @ self.hand_poses[1](t)
        return np.stack([right, left], axis=1)

    def joint_angles(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 2, 22) human joint angles of the right and left hand."""
        return np.stack(
            [grip_posture(curl(t), spread) for curl, spread in zip(self.curls, self.spreads, strict=True)],
            axis=1,
        )

    def keypoints(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 2, 21, 3) world keypoints."""
        frames = self.forearm_frames(t)  # (N, 2, 4, 4)
        q = self.joint_angles(t)  # (N, 2, 22)
        out = []
        for hand, side in enumerate(("right", "left")):
            local = human_keypoints(q[:, hand], side, self.proportions)  # (N, 21, 3)
            rot, pos = frames[:, hand, :3, :3], frames[:, hand, :3, 3]
            out.append(np.einsum("nij,nkj->nki", rot, local) + pos[:, None])
        return np.stack(out, axis=1)

    def work_points(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 3) where the person looks: the cap (``TARGET`` carried with the bottle), drawn half
        way toward the hands while they are away from their grasp (reaching, retreating)."""
        grip = self.grip_frames(t)  # (N, 4, 4)
        hands = self.forearm_frames(t)[:, :, :3, 3].mean(axis=1)  # (N, 3)
        grasped = grip[:, :3, :3] @ self.grasp_centre + grip[:, :3, 3]  # (N, 3)
        return grip[:, :3, :3] @ TARGET + grip[:, :3, 3] + 0.5 * (hands - grasped)

    def camera_frames(self, t: np.ndarray) -> np.ndarray:
        """(N,) -> (N, 4, 4) world frames of the ego-centric camera (OpenCV axes): the head starts off the
        work by ``head_turn`` and turns toward it, keeping ``head_residual`` of the turn."""
        work = self.work_points(t)  # (N, 3)
        eye = EYE + self.head_offset + self.head_follow * (work - TARGET) + self.head_sway(t)  # (N, 3)
        settle = self.head_residual + (1 - self.head_residual) * np.exp(-t / self.head_settle_time)  # (N,)
        yaw, pitch = (settle[:, None] * self.head_turn).T  # (N,), (N,)
        gaze = work + self.gaze_sway(t) - eye  # (N, 3)
        right = np.cross(gaze, UP)
        right /= np.linalg.norm(right, axis=-1, keepdims=True)
        turned = np.einsum("nij,nj->ni", small_rotation(right * pitch[:, None]), gaze)
        turned = np.einsum("nij,nj->ni", rot_z(yaw), turned)
        return look_at(eye, eye + turned)


# ----- the demonstrator ------------------------------------------------------------------------------
RIGHT_TIP_GAP = 0.012  # m, open fingertips this far off the cap's far side before closing
LEFT_PALM_GAP = 0.012  # m, palm this far off the body before closing
RIGHT_APPROACH = np.array([-0.05, 0.0, 0.12])  # m, rest offset of the right hand from its grasp pose
LEFT_APPROACH = np.array([-0.05, 0.12, 0.02])  # m
RETREAT_TIME = 0.8  # s


def _right_grasp_frame(bottle: Bottle, proportions: HandProportions, spread: float) -> np.ndarray:
    """Right forearm frame in the grip frame: fingers down, palm to the person, ff/mf pads off the cap."""
    kp = human_keypoints(grip_posture(np.full(5, RELAXED_CURL), spread), "right", proportions)  # (21, 3)
    centres, _ = tactile_sites(kp, "right")  # (20, 3)
    pads = RIGHT_HAND_ROTATION @ (0.5 * (centres[10] + centres[13]))  # ff and mf distal pads, grip frame
    cap_mid = bottle.cap_joint_xyz[2] + 0.5 * bottle.cap_height
    target = np.array([bottle.cap_radius + RIGHT_TIP_GAP, 0.0, cap_mid])
    return _frame(RIGHT_HAND_ROTATION, target - pads)


def _left_grasp_frame(bottle: Bottle, proportions: HandProportions, spread: float) -> np.ndarray:
    """Left forearm frame in the grip frame: fingers forward, palm toward the body at 45 % of its height."""
    kp = human_keypoints(grip_posture(np.full(5, RELAXED_CURL), spread), "left", proportions)  # (21, 3)
    palm = LEFT_HAND_ROTATION @ (0.4 * kp[0] + 0.6 * kp[[5, 9, 13, 17]].mean(axis=0))
    target = np.array([-0.01, bottle.body_radius + LEFT_PALM_GAP + 0.012, 0.45 * bottle.body_height])
    return _frame(LEFT_HAND_ROTATION, target - palm)


def _offset(frame: np.ndarray, shift: np.ndarray) -> np.ndarray:
    out = frame.copy()
    out[:3, 3] += shift
    return out


def skin_overlap(frame: np.ndarray, q_h: np.ndarray, side: str, proportions: HandProportions, cyl) -> float:
    """Deepest overlap (m) of the skin capsules of a hand posed at frame (4, 4) with the bottle."""
    kp = human_keypoints(q_h, side, proportions) @ frame[:3, :3].T + frame[:3, 3]  # (21, 3)
    segments, radii = bone_capsules(kp)  # (24, 2, 3), (24,)
    s = np.linspace(0.0, 1.0, 6)[:, None, None]
    points = segments[None, :, 0] + s * (segments[None, :, 1] - segments[None, :, 0])  # (6, 24, 3)
    return float(press_depth(points, radii, cyl).max())


def clear_of_bottle(
    frame: np.ndarray, outward: np.ndarray, side: str, proportions: HandProportions, spread: float, bottle
) -> np.ndarray:
    """The grasp frame moved along ``outward`` in 2 mm steps until the relaxed hand's skin is clear."""
    cyl, relaxed = bottle_cylinders(bottle), grip_posture(np.full(5, RELAXED_CURL), spread)
    for step in range(50):
        moved = _offset(frame, 0.002 * step * outward)
        if skin_overlap(moved, relaxed, side, proportions, cyl) == 0.0:
            return moved
    raise RuntimeError(f"the {side} hand stays inside bottle {bottle.name} 10 cm out of its grasp pose")


def demonstrate(
    trajectory: int,
    bottle_id: int,
    bottle: Bottle,
    proportions: HandProportions,
    duration: float,
    rng: np.random.Generator,
    cfg: CaptureConfig,
) -> Demonstration:
    """Draw one demonstration of ``duration`` s: its timing, grasps, turns and sways from ``rng``, its
    placement, lift and head motion within ``cfg``'s ranges."""
    speed = rng.uniform(0.8, 1.25)
    press = rng.uniform(0.001, 0.0025)  # m, how hard the fingers squeeze
    spreads = (rng.uniform(0.0, 0.08), rng.uniform(0.0, 0.06))
    n_right = int(rng.integers(3, 6))  # digits on the cap: th, ff, mf (+ rf, + lf)
    idle = rng.uniform(0.5, 0.75)  # curl of right digits that do not grip
    max_curl = np.where(np.arange(5) < n_right, 0.95, idle)

    right_grasp = clear_of_bottle(
        _right_grasp_frame(bottle, proportions, spreads[0]), np.array([1.0, 0, 0]), "right", proportions,
        spreads[0], bottle,
    )  # fmt: skip
    left_grasp = clear_of_bottle(
        _left_grasp_frame(bottle, proportions, spreads[1]), np.array([0, 1.0, 0]), "left", proportions,
        spreads[1], bottle,
    )  # fmt: skip
    right_closed = solve_grasp(right_grasp, bottle, "right", proportions, spreads[0], press, max_curl)
    left_closed = solve_grasp(left_grasp, bottle, "left", proportions, spreads[1], press, np.full(5, 0.95))
    right_closed = np.where(np.arange(5) < n_right, right_closed, idle)
    relaxed = np.full(5, RELAXED_CURL)

    # Left hand: reach, close, hold to the end.
    t_left = rng.uniform(0.7, 1.2) / speed
    left_pose = PoseChannel().key(0.0, _offset(left_grasp, LEFT_APPROACH))
    left_pose.key(t_left, _offset(left_grasp, np.array([0.0, 0.02, 0.0]))).key(
        t_left + 0.3 / speed, left_grasp
    )
    t_hold = t_left + 0.3 / speed + rng.uniform(0.3, 0.5) / speed
    left_curl = Channel(5).key(0.0, relaxed).key(t_left + 0.3 / speed, relaxed).key(t_hold, left_closed)
    hold = Channel(1).key(0.0, 0.0).key(t_left + 0.3 / speed, 0.0).key(t_hold, 1.0)
    t_lifted = t_hold + rng.uniform(0.3, 0.5) / speed

    # Right hand: reach above the cap, descend, then grasp-turn-release cycles.
    t_above = t_left + rng.uniform(0.1, 0.4) / speed
    t_down = t_above + rng.uniform(0.3, 0.45) / speed
    right_pose = PoseChannel().key(0.0, _offset(right_grasp, RIGHT_APPROACH))
    right_pose.key(t_above, _offset(right_grasp, np.array([0.0, 0.0, 0.025]))).key(t_down, right_grasp)
    right_curl = Channel(5).key(0.0, relaxed).key(t_down, relaxed)
    turn, cap = Channel(1).key(0.0, 0.0).key(t_down, 0.0), Channel(1).key(0.0, 0.0).key(t_down, 0.0)
    t, strokes, angle = max(t_down, t_hold), [], 0.0
    while True:
        grip, rotate = rng.uniform(0.25, 0.4) / speed, rng.uniform(0.45, 0.8) / speed
        release, back = rng.uniform(0.2, 0.3) / speed, rng.uniform(0.35, 0.6) / speed
        if t + grip + rotate + release + back + RETREAT_TIME > duration:
            break
        stroke = rng.uniform(0.6, 1.3)  # rad the hand turns
        slip = rng.uniform(0.0, 0.1)  # share of it the cap does not follow
        right_curl.key(t + grip, right_closed).hold(t + grip + rotate)
        right_curl.key(t + grip + rotate + release, relaxed).hold(t + grip + rotate + release + back)
        turn.key(t + grip, 0.0).key(t + grip + rotate, stroke).hold(t + grip + rotate + release)
        turn.key(t + grip + rotate + release + back, 0.0)
        cap.key(t + grip, angle).key(t + grip + rotate, angle + stroke * (1 - slip))
        angle += stroke * (1 - slip)
        strokes.append(stroke)
        t += grip + rotate + release + back
    right_pose.hold(t).key(max(duration, t), _offset(right_grasp, RIGHT_APPROACH))
    for channel in (right_curl, turn, cap, left_curl, hold):
        channel.hold(duration)
    left_pose.hold(duration)
    lift = Channel(1).key(0.0, 0.0).key(t_hold, 0.0).key(max(t_lifted, t_hold), 1.0)
    lift.hold(max(t, t_lifted)).key(max(duration, t, t_lifted), 0.0)  # set down as the right hand leaves
    tilt_axis = rng.uniform(0.0, 2 * np.pi)

    return Demonstration(
        trajectory=trajectory,
        bottle_id=bottle_id,
        bottle=bottle,
        proportions=proportions,
        duration=duration,
        bottle_position=np.array([*rng.uniform(-cfg.placement_range, cfg.placement_range, 2), 0.0]),
        bottle_yaw=0.0,  # a turned round bottle looks the same; its mocap frame is set upright, as in RL
        bottle_sway=Sway.draw(rng, rng.uniform(0.002, 0.004), 0.2, 0.8),
        bottle_tilt=Sway.draw(rng, rng.uniform(0.015, 0.05), 0.2, 0.8),
        hold=hold,
        lift=lift,
        lift_height=float(rng.uniform(0.0, cfg.lift_height)),
        lift_tilt=np.radians(rng.uniform(0.0, cfg.lift_tilt_deg))
        * np.array([np.cos(tilt_axis), np.sin(tilt_axis), 0]),
        grasp_centre=0.5 * (right_grasp[:3, 3] + left_grasp[:3, 3]),
        head_offset=rng.uniform(-cfg.head_offset, cfg.head_offset, 3),
        head_turn=np.radians(rng.uniform(-cfg.head_turn_deg, cfg.head_turn_deg, 2)),
        head_settle_time=cfg.head_settle_time,
        head_residual=cfg.head_residual,
        head_follow=cfg.head_follow,
        head_sway=Sway.draw(rng, cfg.head_sway, 0.1, 0.5),
        gaze_sway=Sway.draw(rng, cfg.head_sway, 0.1, 0.4),
        hand_poses=(right_pose, left_pose),
        turn=turn,
        cap=cap,
        curls=(right_curl, left_curl),
        spreads=spreads,
        info={
            "strokes": len(strokes),
            "cap_angle": float(angle),
            "speed": float(speed),
            "right_digits": n_right,
            "press_depth": float(press),
        },
    )
