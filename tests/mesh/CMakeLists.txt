symfm6d_add_test(symfm6d_mesh_tests
  SOURCES mesh_test.cc mesh_io_test.cc builtin_objects_test.cc keypoints_test.cc
          symmetry_discovery_test.cc model_set_test.cc scanned_objects_test.cc
          symmetry_all_objects_test.cc
  DEPS symfm6d_mesh)
