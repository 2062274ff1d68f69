"""The residual policy on the gait: what reaches the env, and the phase the policy sees."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from vtao_lib.config import load_config
from vtao_lib.sim.scripted import backend_gait
from vtao_lib.study.residual import PHASE_KEY, GaitResidual


class RecordingEnv(gym.Env):
    """Records the actions it is given; observes nothing but a constant."""

    observation_space = spaces.Dict({"joint_pos": spaces.Box(-1.0, 1.0, (2,), np.float32)})
    action_space = spaces.Box(-1.0, 1.0, (46,), np.float32)
    episode_length = 20

    def __init__(self):
        self.actions = []

    def reset(self, *, seed=None, options=None):
        return {"joint_pos": np.zeros(2, np.float32)}, {}

    def step(self, action):
        self.actions.append(np.asarray(action))
        return {"joint_pos": np.zeros(2, np.float32)}, 0.0, False, False, {}


def test_the_env_gets_the_gait_plus_the_scaled_residual_clipped_and_the_policy_sees_the_phase():
    env_cfg = load_config("config/study/baseline_mujoco.yaml").env  # MuJoCo gait: 0.6 s = 9 steps at 15 Hz
    inner = RecordingEnv()
    env = GaitResidual(inner, env_cfg, scale=0.5)
    obs, _ = env.reset()
    assert obs[PHASE_KEY] == pytest.approx([0.0, 1.0, 0.0])
    gait = backend_gait(env_cfg, 20)  # [20, 46]
    residual = np.full(46, 0.4)
    for _ in range(9):
        obs, *_ = env.step(residual)
    assert np.allclose(inner.actions[0], np.clip(gait[0] + 0.2, -1, 1))
    assert np.allclose(inner.actions[8], np.clip(gait[8] + 0.2, -1, 1))
    assert obs[PHASE_KEY] == pytest.approx([0.0, 1.0, 9 / 20], abs=1e-6)  # one full cycle after 9 steps
    env.step(np.zeros(46))
    assert np.allclose(inner.actions[9], gait[9])  # a zero residual is the gait itself
    assert obs[PHASE_KEY].dtype == np.float32 and PHASE_KEY in env.observation_space.spaces
