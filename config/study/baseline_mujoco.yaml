# Study arm "baseline_mujoco": the baseline's PPO and reward on the MuJoCo backend (the "backend" lever alone).
inherit: baseline.yaml
name: study_baseline_mujoco
env:
  backend: mujoco
