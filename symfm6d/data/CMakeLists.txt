symfm6d_add_library(symfm6d_data
  SOURCES tensors.cc
  DEPS symfm6d_preprocess symfm6d_models
  TORCH)
