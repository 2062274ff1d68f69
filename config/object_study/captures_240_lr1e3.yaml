# Issue 14's second probe: the 240-capture profile with 5x the learning rate. At the default scale a
# pre-training run makes 1,000 updates (8 epochs of 4,000 frames, batch 32); with 240 captures the object
# loss of VTAO and VTO stayed at 0.85-0.89 (normalised MSE) on the training frames as on the held-out ones:
# the model underfits O, it does not overfit it. Does a larger step fit more of O in the same updates?
# Its dataset is the 240-capture profile's (the capture does not depend on the learning rate):
#   python -m vtao_lib.pretrain --config config/object_study/captures_240_lr1e3.yaml --variant VTAO \
#       --dataset artifacts/object_captures_240/dataset/vtao.h5 --out artifacts/object_captures_240_lr1e3/pretrain/VTAO
inherit: captures_240.yaml
name: object_captures_240_lr1e3
pretrain:
  learning_rate: 0.001
