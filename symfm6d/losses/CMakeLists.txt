symfm6d_add_library(symfm6d_losses
  SOURCES losses.cc
  DEPS symfm6d_data
  TORCH)
