symfm6d_add_test(symfm6d_preprocess_tests
  SOURCES depth_fill_test.cc normals_test.cc
  DEPS symfm6d_preprocess)
