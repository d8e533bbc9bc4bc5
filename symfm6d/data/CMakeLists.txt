symfm6d_add_library(symfm6d_data
  SOURCES tensors.cc dataset.cc frame_source.cc loader.cc
  DEPS symfm6d_preprocess symfm6d_models symfm6d_io symfm6d_mesh
  TORCH)
