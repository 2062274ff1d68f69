"""The pinch twist: a scripted right-hand motion from the pinch pre-grasp (``env.right_pregrasp: pinch``).

Each cycle the thumb and the first and middle fingertips squeeze the cap (their targets ``press`` inside its
surface) at -``sweep`` rad about its axis, turn together to +``sweep`` (counter-clockwise, unscrewing),
open to the pre-grasp's clearance and turn back. The thumb pushes opposite the two fingers, so the twist
is a couple: it turns the cap without the net sideways push of the fingertip gait (``scripted.py``), which
rocks a free bottle. Each waypoint's joint angles come from the hand's forward kinematics
(``pregrasp.pinch_pose``); the motion then maps them onto the absolute joint-target actions. The left hand
does what the fingertip gait's does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vtao_lib.assets.bottles import Bottle
from vtao_lib.config import EnvConfig
from vtao_lib.sim.left_wrap import hold_actions
from vtao_lib.sim.pregrasp import FINGERTIP_CLEARANCE, pinch_pose, right_pinch_targets
from vtao_lib.sim.scripted import GaitSettings, backend_gait, gait_period, left_rows
from vtao_lib.sim.targets import ACTUATED


@dataclass(frozen=True)
class PinchSettings:
    """One pinch twist: cycle length (s), half the turn of the contacts per cycle (rad), squeeze depth (m)."""

    period_s: float
    sweep: float
    press: float


PINCH = {
    # MuJoCo, seen bottles, first episode each: 10 of 10 honest, 4.1-7.3 rad (a 0.4 rad sweep: 2 of 10,
    # 2.9-4.9 rad; a 6-step cycle: 8 of 10); the study protocol: 20 of 20 (gait_protocol_pinch_mujoco.json)
    "mujoco": PinchSettings(period_s=8 / 15, sweep=0.5, press=0.005),
    # PyBullet's compliant cap takes the press in: MuJoCo's settings turned every bottle 2.3-3.9 rad (0 of
    # 20); on bottles 0, 5, 9 an 8 mm press gave 3.8-5.2 rad, with a 6-step cycle 5.6-7.4 rad (README)
    "pybullet": PinchSettings(period_s=6 / 15, sweep=0.5, press=0.008),
}


def pinch_waypoints(period: int, sweep: float, press: float) -> list[tuple[float, float]]:
    """(turn rad, gap m) of each control step of one ``period``-step cycle: squeezed at -sweep, turning to
    +sweep squeezed, open at +sweep, turning back open (a quarter cycle each, the turn the rest)."""
    quarter = max(period // 4, 1)
    turning = max(period - 3 * quarter, 1)
    return (
        [(-sweep, -press)] * quarter
        + [(-sweep + 2 * sweep * (k + 1) / turning, -press) for k in range(turning)]
        + [(sweep, FINGERTIP_CLEARANCE)] * quarter
        + [(sweep - 2 * sweep * (k + 1) / quarter, FINGERTIP_CLEARANCE) for k in range(quarter)]
    )


def pinch_gait(
    env_cfg: EnvConfig,
    bottle: Bottle,
    home: np.ndarray,
    base: np.ndarray,
    steps: int,
    settings: PinchSettings | None = None,
) -> np.ndarray:
    """[steps, 46] actions of the pinch twist on ``bottle`` from its pinch pre-grasp (``home`` [24] joint
    angles, forearm at ``base`` [3]) with ``settings`` (default: the backend's); the left hand's components
    those of the fingertip gait."""
    settings = settings or PINCH[env_cfg.backend]
    period = gait_period(env_cfg.physics.control_hz, settings.period_s)
    cycle = pinch_waypoints(period, settings.sweep, settings.press)
    window = env_cfg.physics.finger_action_window
    poses = {}  # waypoint -> right-hand action [20]
    actions = left_rows(np.arange(steps), steps)  # [steps, 46], the right hand's components 0
    for t in range(steps):
        waypoint = cycle[t % len(cycle)]
        if waypoint not in poses:
            q = pinch_pose(home, base, right_pinch_targets(bottle, *waypoint))
            poses[waypoint] = np.clip((q[ACTUATED] - home[ACTUATED]) / window, -1.0, 1.0)
        actions[t, :20] = poses[waypoint]
    return actions


def scripted_actions(env, settings: GaitSettings | None = None) -> np.ndarray:
    """[episode_length, 46] the scripted twist of ``env``'s episode (call after its reset): the pinch twist
    from a pinch pre-grasp, else the fingertip gait with ``settings`` (default: the backend's); from the
    left wrap, the left hand holds the body (``left_wrap.hold_actions``)."""
    if env.cfg.right_pregrasp == "pinch":
        home, base = env.scene.right_home()
        actions = pinch_gait(env.cfg, env.scene.bottle, home, base, env.episode_length)
    else:
        actions = backend_gait(env.cfg, env.episode_length, settings)
    if env.cfg.left_pregrasp == "wrap":
        home, root = env.scene.left_home()
        actions[:, 20:] = hold_actions(env.cfg, env.scene.bottle, home, root, env.episode_length)
    return actions
