symfm6d_add_test(symfm6d_tensor_tests
  SOURCES tensor_test.cc op_counter_test.cc
  DEPS symfm6d_tensor
  TORCH)
