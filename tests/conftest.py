"""Shared test setup: MuJoCo renders offscreen through EGL (set before any test module imports mujoco)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
