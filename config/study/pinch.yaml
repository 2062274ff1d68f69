# The right pinch and its twist (see pinch_mujoco.yaml) on PyBullet.
inherit: baseline.yaml
name: study_pinch
env:
  right_pregrasp: pinch
