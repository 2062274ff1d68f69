# Study arm "rel_asym_explained_sac_mujoco": asym_explained_sac_mujoco with relative targets and an action
# average (Twisting Lids: target += 0.1 x action, EMA 0.75); the policy also sees the held targets.
inherit: asym_explained_sac_mujoco.yaml
name: study_rel_asym_explained_sac_mujoco
env:
  physics:
    target_mode: relative
    relative_target_scale: 0.1
    action_ema: 0.75
