# Study arm "honest_ppo": the baseline's PPO with honesty-aware training: a training episode ends at a step
# that breaks the honesty limits, and the angle and speed terms pay only for explained rotation.
inherit: baseline.yaml
name: study_honest_ppo
env:
  training_signal:
    terminate_on_break: true
    pay_explained_only: true
