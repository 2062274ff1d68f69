# PyBullet's pinch twist (pinch.yaml) with the left hand wrapped round the body (sim/left_wrap.py), as
# pinch_wrap_mujoco.yaml on MuJoCo.
inherit: pinch.yaml
name: study_pinch_wrap
env:
  left_pregrasp: wrap
