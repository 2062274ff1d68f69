# The right pinch (sim/pregrasp.py): the thumb opposed to the first and middle fingers around the cap, and
# its twist (sim/pinch_gait.py), a couple without the fingertip gait's sideways push. The issue's "grasp
# geometry" arm; measured first as a scripted twist (benchmarks/gait_protocol.py --config this file).
inherit: baseline_mujoco.yaml
name: study_pinch_mujoco
env:
  right_pregrasp: pinch
