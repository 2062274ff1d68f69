# Study arm "pinch_left_guard_asym_ppo_mujoco": the right hand plays the pinch twist (20 of 20 honest in
# stage 1 alone, results/benchmarks/gait_protocol_pinch_mujoco.json), the policy acts on the left hand only
# (20 joints and the 6 base components, study/left_policy.py), on the gait-parameter arm's training signal
# (guard penalty, paid for explained rotation, asymmetric critic, critic warm-up, KL limit). With the bottle
# free the pinch turns the whole bottle instead of its cap (0 of 20): can the left hand learn to hold it?
inherit: guard_asym_explained_ppo_mujoco.yaml
name: study_pinch_left_guard_asym_ppo_mujoco
env:
  right_pregrasp: pinch
learnability:
  left_only: true
  log_std_init: -1.0           # std 0.37 of the [-1, 1] action
  critic_warmup_steps: 6144
  learning_rate: 0.0001
  target_kl: 0.01
