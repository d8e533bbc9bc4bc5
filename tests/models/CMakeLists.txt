symfm6d_add_test(symfm6d_models_tests
  SOURCES models_test.cc parity_test.cc reordered_test.cc
  DEPS symfm6d_models nlohmann_json::nlohmann_json
  TORCH)

# TorchScript export (C++ and Python round trips) and the folded inference path.
symfm6d_add_test(symfm6d_models_export_tests
  SOURCES export_test.cc
  DEPS symfm6d_models nlohmann_json::nlohmann_json
  TORCH)
