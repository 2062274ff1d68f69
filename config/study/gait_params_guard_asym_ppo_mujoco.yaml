# Study arm "gait_params_guard_asym_ppo_mujoco": the policy's action is the scripted gait's press and sweep
# amplitude, chosen at every control step (study/gait_parameters.py), on the residual arms' training signal
# (guard penalty, paid for explained rotation, asymmetric critic, critic warm-up, KL limit). The residual
# learners never turned the bottles the default gait fails. The gait sweep (benchmarks/gait_sweep.py,
# results/benchmarks/gait_sweep_mujoco.json) found the 0.4 s cycle better than the 0.6 s one (13 of 20
# honest against 11), the turning settings in a narrow band (press 0.3; 0.15 turns nothing, 0.5 turns the
# cap backwards; amplitude -0.2 to -0.3), and a best setting per bottle worth 14 of 20. Can PPO learn to
# choose the settings per bottle, and beyond that per step, from the privileged state?
inherit: guard_asym_explained_ppo_mujoco.yaml
name: study_gait_params_guard_asym_ppo_mujoco
learnability:
  gait_parameters: true
  gait_period_s: 0.4
  log_std_init: -1.0           # std 0.37 of the [-1, 1] action: press +-0.03, amplitude +-0.04
  critic_warmup_steps: 6144
  learning_rate: 0.0001
  target_kl: 0.01
