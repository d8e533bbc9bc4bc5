symfm6d_add_library(symfm6d_tensor
  SOURCES tensor.cc op_counter.cc
  DEPS symfm6d_core Eigen3::Eigen
  TORCH)
