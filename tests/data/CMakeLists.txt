symfm6d_add_test(symfm6d_data_tests
  SOURCES tensors_test.cc dataset_test.cc frame_source_test.cc
  DEPS symfm6d_data symfm6d_render symfm6d_eval nlohmann_json::nlohmann_json
  TORCH)
