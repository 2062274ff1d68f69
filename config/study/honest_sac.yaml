# Study arm "honest_sac": SAC (one update per env step, replay sized to the budget) with the same
# honesty-aware training signal as honest_ppo.
inherit: honest_ppo.yaml
name: study_honest_sac
learnability:
  algorithm: sac
  batch_size: 256
  learning_rate: 0.0003
  buffer_size: 200000
  learning_starts: 5000
