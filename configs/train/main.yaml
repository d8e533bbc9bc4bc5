# The main job (scripts/main.sh): the CPU configuration of the network trained on the small
# generated benchmark of configs/generate/main.yaml (500 training scenes), 2,000 steps, sized to
# train in about 32 minutes on a 2-core machine at 0.9 s per step. Keys and defaults:
# configs/train/default.yaml; why these settings: docs/training.md.
model: ../model/cpu_small.yaml

data:
  dataset: out/main/data      # written by symfm6d_generate in scripts/main.sh
  num_views: 3
  points_per_view: 1024       # 160x120 views: about 1 in 19 pixels, as the reference's 1 in 24
  min_points: 200
  workers: 1                  # one loader thread next to the network's threads

train:
  epochs: 4                   # 4 x 500 scenes; 3 x 250 scored 4 ADD(-S) AUC points lower on validation
  batch_size: 1
  lr: 0.001                   # the peak rate, after the warm-up
  schedule: cosine            # ends at min_lr: the last checkpoint is taken at the lowest rate
  warmup_steps: 50
  min_lr: 0.00001
  clip_grad_norm: 10
  precise_bn_samples: 50      # evaluation-mode batch-norm statistics of 50 training samples

loss:
  symmetry_aware: true

eval:
  overlays: 6
