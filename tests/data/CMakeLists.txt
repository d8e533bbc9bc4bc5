symfm6d_add_test(symfm6d_data_tests
  SOURCES tensors_test.cc
  DEPS symfm6d_data
  TORCH)
