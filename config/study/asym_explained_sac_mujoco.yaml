# Study arm "asym_explained_sac_mujoco": explained_sac_mujoco with an asymmetric critic: the critics also see
# cap_state (the cap angle and speed and the fingertip-to-cap distances the reward depends on); the
# policy's inputs stay the privileged state.
inherit: explained_sac_mujoco.yaml
name: study_asym_explained_sac_mujoco
learnability:
  asymmetric_critic: true
