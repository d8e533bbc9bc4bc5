symfm6d_add_library(symfm6d_eval
  SOURCES pose_error.cc auc.cc
  DEPS symfm6d_geometry nanoflann::nanoflann)
