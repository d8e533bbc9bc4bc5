symfm6d_add_library(symfm6d_tensor
  SOURCES tensor.cc
  DEPS symfm6d_core Eigen3::Eigen
  TORCH)
