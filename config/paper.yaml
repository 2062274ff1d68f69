# The paper's scale. Every number the paper gives is stated here with its value (section in brackets);
# what the paper leaves open (PyBullet physics, which replaces Isaac Gym) is inherited from default.yaml.
inherit: default.yaml
name: paper
env:
  image_size: 224              # RGB 224x224x3 [Method A, VTAO dataset]
  reward:                      # [Method C, stage-specific rewards]
    alpha1: -5.0
    alpha2: 0.05
    alpha3: 0.5
    alpha4: 1.1
    alpha5: 0.5
    beta1: 1.0
    beta2: 1.0
    beta3: 1.0
    angle_cap: 4.0             # min(a_c, 4.0)
    left_target_offset_y: -0.06  # p_t = (x0, y0 - 0.06, z0)
  honesty:
    success_angle: 4.0         # success: cap rotated more than 4 rad [Experiments A, Metrics]
bottles:
  count: 15                    # 15 ShapeNet bottles: 10 seen, 5 unseen [Experiments A]
  seen: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
  unseen: [10, 11, 12, 13, 14]
task_figures:
  image_sizes: [224, 96]
