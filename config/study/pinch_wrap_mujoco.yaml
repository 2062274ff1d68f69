# The right pinch (pinch_mujoco.yaml) with the left hand wrapped round the body (sim/left_wrap.py): its
# scripted hold squeezes the five pads into the body while the pinch twists the cap. Measured first as a
# scripted bimanual twist in stage 2 (benchmarks/gait_protocol.py --config this file --stage 2).
inherit: pinch_mujoco.yaml
name: study_pinch_wrap_mujoco
env:
  left_pregrasp: wrap
