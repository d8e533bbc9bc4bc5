symfm6d_add_test(symfm6d_distributed_tests
  SOURCES process_group_test.cc
  DEPS symfm6d_distributed symfm6d_models
  TORCH)
symfm6d_add_test(symfm6d_data_parallel_tests
  SOURCES data_parallel_test.cc
  DEPS symfm6d_engine symfm6d_distributed
  TORCH)
