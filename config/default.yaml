# CPU scale: the profile `make reproduce` runs on a 2-core laptop-class machine.
# Profiles change sizes and budgets, never definitions: env.reward and env.honesty are the same in every
# profile (tests/test_config.py checks it). Every key is documented in config/schema.json.
name: default
seed: 0
device: auto

env:
  episode_length: 100          # control steps (6.7 s at 15 Hz)
  image_size: 96               # px; the paper uses 224 (paper.yaml)
  tactile_threshold: 0.05      # N; a sensor reads 1 above it (sim analogue of the glove's 0.4 V)
  init_joint_noise: 0.05       # rad
  init_base_noise: 0.01        # m
  fall_tilt: 0.8               # rad; stage 2 ends when the bottle tips further
  fall_distance: 0.15          # m; stage 2 ends when the bottle is pushed further
  physics:
    physics_hz: 480            # see README "Physics settings": 240 Hz lets fast fingers spin the cap
    control_hz: 15             # 32 substeps; at 30 Hz PPO found no twist in 113k steps (README)
    solver_iterations: 30
    hand_self_collision: false
    finger_force: 0.4          # N·m: the distal joint then presses at most about 13 N
    wrist_force: 0.8           # N·m: the wrist orients the hand, the fingers twist
    base_force: 10.0           # N the arm pushes with (the z joint also carries the hand's weight)
    base_torque: 2.0           # N·m: more turns the thumb into a 100 N wedge against the body
    position_gain: 0.2
    finger_max_speed: 4.0      # rad/s, through the motor (not Bullet's maxJointVelocity)
    finger_action_window: 0.6  # rad: finger targets span the pre-grasp pose +- 0.6 (clipped to limits)
    target_rate_limit: 0.3     # rad per control step (4.5 rad/s at 15 Hz)
    base_rate_limit: 0.02      # m (or rad) per control step (0.3 m/s)
    finger_inertia_scale: 3.0
    lateral_friction: 1.0
    cap_joint_friction: 0.05   # N·m: a loosened cap; random rubbing does not turn it far
    base_reach: 0.08           # m: left base targets span the initial pose +- 8 cm
    base_turn: 0.4             # rad
    cap_mass: 0.02             # kg
    cap_contact_stiffness: 6000.0  # N/m: a compliant grip surface (20 N at 3.3 mm)
    cap_contact_damping: 40.0  # N·s/m
    bottle_mass: 0.3           # kg
  reward:
    alpha1: -5.0
    alpha2: 0.05
    alpha3: 0.5
    alpha4: 1.1
    alpha5: 0.5
    beta1: 1.0
    beta2: 1.0
    beta3: 1.0
    angle_cap: 4.0
    cap_speed_bound: 3.0       # rad/s; tighter than VTDexManip's 10 (README "Reward")
    left_target_offset_y: -0.06
  honesty:
    success_angle: 4.0
    min_explained_fraction: 0.8
    max_penetration: 0.005
    max_contact_force: 20.0
    slip_tolerance: 1.0
    max_hand_joint_speed: 8.0  # rad/s: twice the motors' speed limit

bottles:
  seed: 2025
  count: 15
  seen: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
  unseen: [10, 11, 12, 13, 14]

learnability:
  stage1_timesteps: 150000
  stage2_timesteps: 100000
  n_envs: 2
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.96
  gae_lambda: 0.95
  clip_range: 0.2
  net_arch: [256, 256, 128]
  log_std_init: -0.5
  eval_episodes: 10
  eval_every: 30000

task_figures:
  image_sizes: [224, 96]
  scripted_steps: 100
