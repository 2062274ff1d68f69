# Issue 14's probe: does object understanding grow with the number of captured trajectories? The default
# profile with 240 captures instead of 80 (the paper captured 216), the same pre-training (8 epochs of
# 4,000 frames: the same number of updates, three times as many bottle placements and head paths).
#   snakemake --cores 2 --configfile config/object_study/captures_240.yaml \
#       artifacts/object_captures_240/pretrain/VTAO/encoder.pt artifacts/object_captures_240/pretrain/VTO/encoder.pt
#   python benchmarks/object_understanding.py --config config/object_study/captures_240.yaml --out ...
inherit: ../default.yaml
name: object_captures_240
dataset:
  capture:
    trajectories: 240
