# Study arm "grip_stop_pinch_wrap_ppo_mujoco" (issue 29 §3): grip_pinch_wrap_ppo_mujoco with its training
# episodes ended at the first control step that breaks a limit of gate v2 (training_signal.terminate_on_break
# with the v2 signal: any per-substep peak at its limit, the penetration, the control-step force, or an
# unexplained rotation), so that no reward follows a step no hand could make. Why: in 90 minutes the
# guard alone left grip_pinch_wrap at 5-25 % honest with 95-100 % raw: the cap spun past 30 rad/s on its
# hinge and the body pressed past 46 N, while reaching 4 rad early pays 2 a step for the rest of the episode.
inherit: grip_pinch_wrap_ppo_mujoco.yaml
name: study_grip_stop_pinch_wrap_ppo_mujoco
env:
  training_signal:
    terminate_on_break: true
    break_min_rotation: 0.05   # rad a step: the scripted pinch's release lets the cap spring back 0.012 rad
                               # unexplained, which at 0.01 ended its episodes after 5 steps on 8 of 10 bottles
