# Issue 14's third probe: the default profile with a quarter of the image masked less. A supervised CNN
# recovers O's position and rotation from the default frames to 0.45 x the mean predictor
# (benchmarks/object_ceiling.py), VTAO only to 0.72 / 0.82 x, and its encoder sees a quarter of the patches
# (r_v 0.75, the paper's) while it learns O. Does seeing more of the frame while pre-training recover more
# of O? Its dataset is the default profile's (masking does not change the capture):
#   python -m vtao_lib.pretrain --config config/object_study/image_mask_025.yaml --variant VTAO \
#       --dataset artifacts/default/dataset/vtao.h5 --out artifacts/object_image_mask_025/pretrain/VTAO
inherit: ../default.yaml
name: object_image_mask_025
pretrain:
  masking:
    r_v: 0.25
