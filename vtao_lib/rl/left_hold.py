"""Stage 2 with the left hand's grasp given: the wrap's scripted hold, and optionally a residual on it.

Stage 2 of the learnability study's end-to-end wrap arm lost its stage-1 twist because PPO's left hand let
the free body go (README "The left wrap"): the paper's stage-2 left reward pays the palm's distance to the
body, not the grip. Here the left hand's 26 action components (20 joints, 6 base) are the scripted hold of
the episode's bottle (``sim/left_wrap.hold_actions``, solved once per bottle) plus ``residual`` times the
policy's left part, clipped to the action box; the right hand's 20 stay the policy's. The action space
keeps its 46 components, so the stage-1 weights load unchanged. Used by the curriculum's stage 2 with
``rl.left_hold`` and by study arms with ``learnability.left_hold`` (and ``left_hold_stage1``: stage 1
plays the hold too). A documented deviation: the paper learns both hands.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from vtao_lib.config import EnvConfig
from vtao_lib.sim.left_wrap import hold_actions

LEFT_ACTIONS = slice(20, 46)  # the left hand's 20 joints, then its 6 base components


class LeftHold(gym.Wrapper):
    """The env's action: the policy's right-hand part, the hold + ``residual`` x the policy's left part."""

    def __init__(self, env: gym.Env, env_cfg: EnvConfig, residual: float):
        if env_cfg.left_pregrasp != "wrap":
            raise ValueError(
                f"LeftHold: the hold is the wrap's, got env.left_pregrasp {env_cfg.left_pregrasp!r}"
            )
        super().__init__(env)
        self.env_cfg, self.residual = env_cfg, residual
        self._holds: dict[int, np.ndarray] = {}  # bottle index -> [26] hold action
        self.hold = np.zeros(LEFT_ACTIONS.stop - LEFT_ACTIONS.start)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        scene = self.env.unwrapped.scene
        if scene.bottle_index not in self._holds:
            home, root = scene.left_home()
            self._holds[scene.bottle_index] = hold_actions(self.env_cfg, scene.bottle, home, root, 1)[0]
        self.hold = self._holds[scene.bottle_index]
        return obs, info

    def step(self, action):
        applied = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        applied[LEFT_ACTIONS] = np.clip(self.hold + self.residual * applied[LEFT_ACTIONS], -1.0, 1.0)
        return self.env.step(applied)
