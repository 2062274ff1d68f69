# Study arm "honest_sac_mujoco": honest_sac on the MuJoCo backend.
inherit: honest_sac.yaml
name: study_honest_sac_mujoco
env:
  backend: mujoco
