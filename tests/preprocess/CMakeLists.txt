symfm6d_add_test(symfm6d_preprocess_tests
  SOURCES depth_fill_test.cc normals_test.cc neighbours_test.cc sampling_test.cc
          sample_builder_test.cc augment_test.cc
  DEPS symfm6d_preprocess)

# Against the reference loader's indices in ../shared/reference/parity (SYMFM6D_PARITY_DIR).
symfm6d_add_test(symfm6d_preprocess_parity_tests
  SOURCES neighbours_parity_test.cc
  DEPS symfm6d_preprocess symfm6d_tensor
  TORCH)
