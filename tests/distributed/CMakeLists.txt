symfm6d_add_test(symfm6d_distributed_tests
  SOURCES process_group_test.cc
  DEPS symfm6d_distributed symfm6d_models
  TORCH)
