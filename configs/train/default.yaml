# symfm6d_train / symfm6d_eval / symfm6d_infer experiment configuration
# (symfm6d::engine::ExperimentConfig). Every key is optional; the values below are the defaults
# unless a comment says otherwise. Override any key on the command line with
#   --set section.key=value      (for example --set train.lr=2e-4 --set loss.symmetry_aware=false)
# A misspelt key is an error that names the nearest valid one. Units: metres, degrees.

model: ../model/paper.yaml    # a model config file (relative to this file) or an inline mapping

data:
  dataset: ""                 # dataset root; BOP: models/ (models_info.json, obj_*.ply) and splits
  format: bop                 # bop | ycbv (YCB-Video layout; splits are dataset_config/{split}_data_list.txt)
                              # | mvycb (MV-YCB SymMovCam; splits are image_sets/{split}.txt)
  train_split: train
  val_split: val              # validated after every epoch when the folder exists
  test_split: test            # symfm6d_eval's default split
  num_views: 3                # views fused per sample (1: single-view FFB6D-style samples)
  max_train_scenes: -1        # -1: all scenes of the split
  max_val_scenes: -1
  workers: 2                  # loader threads building samples ahead of the network
  groups_file: ""             # fixed evaluation view groups (JSON); empty: consecutive image ids;
                              # groups longer than num_views keep their first num_views images
  augment: true               # training only; evaluation never augments
  color_jitter: true          # torchvision ColorJitter(0.2, 0.2, 0.2, 0.05), as the reference
  rgb_noise: true             # the reference's rgb_add_noise (HSV, sharpen, blur, noise)
  depth_noise_sigma_per_m2: 0 # Gaussian depth noise sigma = this * z^2 (0: off)
  camera_noise_rotation_deg: 0    # perturb the poses of views 1.. (WiggleCam-style robustness)
  camera_noise_translation_m: 0
  min_visib_fract: 0.0        # annotated objects less visible than this become background
  points_per_view: 12800      # the reference's 480*640/24; a multiple of 256
  min_points: 400             # views with fewer valid depth pixels are rejected (skipped)
  fill_depth: true            # ip_basic hole filling, as the reference
  num_hypotheses: 16          # symmetry hypothesis slots per object
  continuous_steps: 16        # hypotheses per continuous symmetry axis
  num_keypoints: 8            # must equal the model's n_keypoints

train:
  epochs: 1
  batch_size: 1
  lr: 0.0001
  optimizer: adam             # adam (the references') | sgd (with momentum)
  momentum: 0.9               # sgd only
  schedule: constant          # constant | cyclic (FFB6D: lr..cyclic_max_lr) | plateau (SyMFM6D)
                              # | cosine (linear warm-up to lr, then a half cosine to min_lr)
  cyclic_max_lr: 0.001
  cyclic_step_size: 1000      # iterations up (and down) of the cyclic schedule
  plateau_factor: 0.5         # plateau: multiply lr by this when the validation loss stalls
  plateau_patience: 3         # epochs
  warmup_steps: 0             # cosine: iterations of linear warm-up
  min_lr: 0                   # cosine: the rate of the last step
  precise_bn_samples: 0       # > 0: batch-norm statistics re-estimated over this many training
                              # samples before every validation and checkpoint (0: the layers'
                              # running averages; RandLA-Net's momentum keeps ~the last sample's)
  clip_grad_norm: 0           # > 0: clip the global gradient norm
  max_steps: -1               # stop after this many optimiser steps (-1: run all epochs)
  init_checkpoint: ""         # start from these weights (e.g. a single-view run's best.pt)
  threads: 0                  # torch threads (0: all cores; under --nproc N: cores / N)
  # Data-parallel training (symfm6d_train --nproc N, torchrun, or RANK/WORLD_SIZE/MASTER_ADDR/
  # MASTER_PORT from a scheduler): batch_size is per process, a step uses batch_size * N samples.
  sync_bn: false              # batch-norm statistics over all processes (torch SyncBatchNorm)
  bucket_mb: 25               # gradient all-reduce bucket size (torch DDP's bucket_cap_mb)
  dist_backend: auto          # auto (nccl for --device cuda, gloo for cpu) | gloo | nccl
  dist_timeout_s: 1800        # a process waits this long for the others (rendezvous, collectives,
                              # rank 0's validation) before it stops with an error
  amp: false                  # CUDA only: forward pass under bfloat16 autocast

loss:
  # The reference code weights segmentation 2, keypoints 1, centre 1 (train_ycb.py); the paper's
  # text puts the weight 2 on the keypoint term instead. The code's choice is the default.
  seg_weight: 2.0
  kp_weight: 1.0
  ctr_weight: 1.0
  focal_gamma: 2.0
  symmetry_aware: true        # the paper's symmetry-aware keypoint loss (false: annotated pose)

eval:
  bandwidth_m: 0.04           # mean-shift bandwidth
  centre_filter: true         # keep keypoint votes of points whose centre vote lies near the centre
  centre_filter_factor: 0.8   # ... within this times the object radius
  min_points: 10              # fewer points of a class: no pose
  multi_instance: false       # one pose per centre-vote mode instead of one per class
  icp: false                  # refine poses with point-to-point ICP on their segmented points
  icp_iterations: 20          #   (beyond the reference; the README reports whether it helps)
  icp_max_distance_m: 0.02    #   correspondences farther than this are ignored
  min_object_points: 20       # ground-truth objects with fewer points in the fused cloud are not scored
  max_threshold_m: 0.1        # AUC range (YCB-Video: 10 cm)
  accuracy_threshold_m: 0.02  # the "< 2 cm" accuracy
  max_samples: -1             # validation: at most this many samples (-1: all)
  overlays: 4                 # symfm6d_eval: overlay pictures of the first N groups
  matching: auto              # estimates to ground truth: bop (bop_toolkit: the n best-scoring per
                              # object), ycbv (the best-scoring per class), optimistic-lowest-error
                              # (the lowest error whatever the score), auto (ycbv for data.format
                              # ycbv, else bop)
  model_points: toolbox       # the points ADD / ADD-S average over: toolbox (bop_toolkit: the vertices
                              # of models_eval/, else of models/; YCB-Video: all of points.xyz) |
                              # samples (2,000 surface samples; faster on dense meshes)
  instances_file: ""          # symfm6d_eval: score exactly the objects listed in this instances.csv
                              # (another evaluation's; a miss is an infinite error): the common
                              # list of paired comparisons; empty: min_object_points decides
