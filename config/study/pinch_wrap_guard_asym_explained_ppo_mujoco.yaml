# Study arm "pinch_wrap_guard_asym_explained_ppo_mujoco": the end-to-end PPO of
# pinch_guard_asym_explained_ppo_mujoco (every joint of both hands, absolute targets; guard penalty, paid
# for explained rotation, asymmetric critic; no scripted prior) with the left hand starting wrapped round
# the body (env.left_pregrasp: wrap, sim/left_wrap.py). Its scripted hold with the pinch twist is the first
# controller that turns a free bottle's cap (stage-2 protocol, README): can PPO learn the hold?
# Deviation: the stage-2 left target p_t is the wrap's own palm position (offset 0): the paper's p_t is
# 6 cm toward the bottle from a pre-grasp 6 cm off the body, i.e. the body's surface, where the wrap's palm
# already is; 6 cm from the wrap would be inside the bottle.
inherit: pinch_guard_asym_explained_ppo_mujoco.yaml
name: study_pinch_wrap_guard_asym_explained_ppo_mujoco
env:
  left_pregrasp: wrap
  reward:
    left_target_offset_y: 0.0
