# Study arm "guard_asym_explained_ppo_mujoco": asym_explained_ppo_mujoco with a penalty just inside the honesty
# limits (honesty.guard_penalty): 1 per 5 N of link force beyond 15 N and per 1.25 mm of penetration beyond
# 3.75 mm, every control step. Its screen showed why: the training episodes that turned the cap furthest
# (2.5 rad at 184k steps) pressed 39-76 N, so force, not the explained share, held them back.
inherit: asym_explained_ppo_mujoco.yaml
name: study_guard_asym_explained_ppo_mujoco
env:
  training_signal:
    guard_weight: 1.0
