"""vtao_lib: the shared library of the VTAO-BiManip reproduction compendium.

Importing it registers the gymnasium environment ``vtao/BimanualBottleCap-v0`` and, unless the caller chose
one, points MuJoCo's offscreen rendering at EGL (no screen needed; mujoco reads ``MUJOCO_GL`` once, when it
is first imported, so a script that imports mujoco before vtao_lib sets it itself).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402

ENV_ID = "vtao/BimanualBottleCap-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="vtao_lib.sim.env:BimanualBottleCapEnv")
