# Study arm "gait_params_wide_guard_asym_ppo_mujoco": gait_params_guard_asym_ppo_mujoco with twice the
# ranges of press and amplitude (press 0.14-0.46, amplitude -0.5 to -0.1) and the same noise in action
# units, so twice the exploration in the gait's own units: the sweep's best settings of bottles 1 and 4
# (amplitude -0.2) and the untested ones between its grid points lie inside either range; does exploring
# more of the band find more bottles, or break the twists that work?
inherit: gait_params_guard_asym_ppo_mujoco.yaml
name: study_gait_params_wide_guard_asym_ppo_mujoco
learnability:
  gait_press_range: [0.14, 0.46]
  gait_amplitude_range: [-0.5, -0.1]
