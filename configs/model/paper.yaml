# SyMFM6D / FFB6D network as in the papers and the reference code (symfm6d::models::ModelOptions).
# 33,852,972 parameters (ResNet-34); SyMFM6D's unused compress layers are not built.
# Point counts, image size and the number of views are properties of the inputs, not options:
# the reference uses 480x640 images and 12,800 points per view (H, W multiples of 8; points per
# view a multiple of 256).
model: symfm6d          # "symfm6d" (any number of views) or "ffb6d" (one view)
n_classes: 22           # YCB-Video: 21 objects + background
n_keypoints: 8          # SIFT-FPS keypoints per object (the centre is predicted separately)
resnet_depth: 34        # 18 or 34 (BasicBlock ResNet, layer3/4 stride 1, dilation 1)
randla_widths: [32, 64, 128, 256]   # RandLA-Net d_out per layer; layer i outputs 2*d_out[i]
point_features: 9       # xyz (m), rgb (0..255), normal
point_rgb_scale: 1.0    # factor on the colour features before the point stem (1: the references)
knn: 16                 # neighbours of the RandLA and pixel->point index tensors
sub_sampling: 4         # each RandLA-Net layer keeps 1/4 of its points (points per view: a multiple of 4^4)
head_width: 128         # hidden channels of the segmentation / keypoint / centre heads
head_xyz: false         # true: the offset heads also read the point coordinates (not in the references)
psp_dropout: 0.3        # Dropout2d after the PSP module (training only)
up_dropout: 0.15        # Dropout2d after the first two PSP up-sampling blocks (training only)
