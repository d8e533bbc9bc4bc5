symfm6d_add_library(symfm6d_eval
  SOURCES pose_error.cc matching.cc auc.cc report.cc instances.cc paired.cc
  DEPS symfm6d_geometry nanoflann::nanoflann nlohmann_json::nlohmann_json)
