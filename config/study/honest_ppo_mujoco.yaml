# Study arm "honest_ppo_mujoco": honest_ppo on the MuJoCo backend (the "backend" lever with the honest signal).
inherit: honest_ppo.yaml
name: study_honest_ppo_mujoco
env:
  backend: mujoco
