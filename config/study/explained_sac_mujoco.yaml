# Study arm "explained_sac_mujoco": honest_sac_mujoco without the termination: the angle and speed terms pay
# for explained rotation only, and an episode runs on through a step that breaks the honesty limits.
inherit: honest_sac_mujoco.yaml
name: study_explained_sac_mujoco
env:
  training_signal:
    terminate_on_break: false
