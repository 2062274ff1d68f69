# Study arm "grip_pinch_wrap_ppo_mujoco" (issue 29 §3): the study's winning design
# (pinch_wrap_guard_asym_explained_ppo_mujoco: PPO on every joint of both hands from the right pinch and the
# left wrap pre-grasps, normaliser, asymmetric critic) on the physics where a stroke stops paying, trained
# with the signal that follows gate v2.
# - The hands' skin: every hand contact's force rises over 4 mm (skin_solimp [0.5, 0.99, 0.004]) instead of
#   the rigid 1 mm. Measured (results/benchmarks/physics_probe_skin_solimp.json): the scripted pinch twist
#   10 of 10 under gate v2 (single contacts <= 13 N on the cap), the committed stroke's peaks 522 -> 64 N on
#   the cap and 1452 -> 127 N on the body, random actions 0 successes at <= 2.5 mm.
# - The signal (training_signal.gate: v2): the angle and speed terms pay only the rotation a sticking contact
#   turns, and the guard penalty grows inside every per-substep limit of gate v2 (contacts, hinge and joint
#   speeds, the hands' mutual force, the held bottle), each from 75 % of its limit.
# The cap keeps its 0.05 N·m: 0.08 cost the scripted pinch 4 of its 10 successes, 0.1 eight (its 13 N
# squeeze holds about 0.2 N·m; physics_probe_cap_friction_soft_contacts.json, every contact that soft).
inherit: pinch_wrap_guard_asym_explained_ppo_mujoco.yaml
name: study_grip_pinch_wrap_ppo_mujoco
env:
  mujoco:
    skin_solimp: [0.5, 0.99, 0.004]
  training_signal:
    gate: v2
