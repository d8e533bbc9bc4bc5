symfm6d_add_library(symfm6d_preprocess
  SOURCES depth_fill.cc normals.cc neighbours.cc sampling.cc sample_builder.cc augment.cc
  DEPS symfm6d_geometry symfm6d::opencv nanoflann::nanoflann)
