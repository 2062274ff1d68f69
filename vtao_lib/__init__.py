"""vtao_lib: the shared library of the VTAO-BiManip reproduction compendium.

Importing it registers the gymnasium environment ``vtao/BimanualBottleCap-v0``.
"""

import gymnasium as gym

ENV_ID = "vtao/BimanualBottleCap-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="vtao_lib.sim.env:BimanualBottleCapEnv")
