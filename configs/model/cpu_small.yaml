# A small network for CPU smoke runs and tests (symfm6d::models::ModelOptions).
# The image stream keeps the ResNet/PSP channel widths (they define the fusion sizes), so the
# saving comes from ResNet-18, narrower RandLA layers and heads. Use small inputs with it, e.g.
# 120x160 images and 1,280 points per view (H, W multiples of 8; points per view a multiple
# of 256).
model: symfm6d          # "symfm6d" (any number of views) or "ffb6d" (one view)
n_classes: 22           # YCB-Video: 21 objects + background
n_keypoints: 8
resnet_depth: 18        # 18 or 34
randla_widths: [16, 32, 64, 128]    # layer i outputs 2*d_out[i] channels; entries must be even
point_features: 9
point_rgb_scale: 0.00392156862745098  # 1/255: colours on the scale of xyz and normals (options.h)
knn: 16
sub_sampling: 4         # each RandLA-Net layer keeps 1/4 of its points (points per view: a multiple of 4^4)
head_width: 64
head_xyz: true          # offset heads also read the point coordinates (beyond the references; options.h)
psp_dropout: 0.3
up_dropout: 0.15
