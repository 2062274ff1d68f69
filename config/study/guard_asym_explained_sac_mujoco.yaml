# Study arm "guard_asym_explained_sac_mujoco": asym_explained_sac_mujoco with the penalty just inside the honesty
# limits of guard_asym_explained_ppo_mujoco (1 per 5 N of link force beyond 15 N and per 1.25 mm of penetration
# beyond 3.75 mm). Its screen turned the cap furthest of all arms (1.02 rad in evaluation) while pressing 46.5 N.
inherit: asym_explained_sac_mujoco.yaml
name: study_guard_asym_explained_sac_mujoco
env:
  training_signal:
    guard_weight: 1.0
