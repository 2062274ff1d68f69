# Study arm "baseline": today's design (PyBullet, PPO with the learnability settings, absolute targets,
# 15 Hz), one env per arm so that two arms share the two cores.
inherit: ../default.yaml
name: study_baseline
learnability:
  n_envs: 1
  n_steps: 1024
  batch_size: 256
  eval_every: 15000
