symfm6d_add_test(symfm6d_geometry_tests
  SOURCES rigid3_test.cc camera_test.cc depth_test.cc pose_fit_test.cc mean_shift_test.cc
          voting_test.cc symmetry_test.cc synthetic_test.cc icp_test.cc
  DEPS symfm6d_geometry)
