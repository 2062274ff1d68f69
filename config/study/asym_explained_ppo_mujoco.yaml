# Study arm "asym_explained_ppo_mujoco": PPO on MuJoCo, paid for explained rotation only (no termination),
# with the asymmetric critic (cap_state).
inherit: baseline_mujoco.yaml
name: study_asym_explained_ppo_mujoco
env:
  training_signal:
    pay_explained_only: true
learnability:
  asymmetric_critic: true
