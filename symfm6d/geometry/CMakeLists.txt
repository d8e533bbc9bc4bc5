symfm6d_add_library(symfm6d_geometry
  SOURCES rigid3.cc camera.cc depth.cc pose_fit.cc mean_shift.cc voting.cc symmetry.cc
          symmetry_io.cc synthetic.cc icp.cc
  DEPS symfm6d_core Eigen3::Eigen nlohmann_json::nlohmann_json nanoflann::nanoflann)
