# The apps run as a user runs them: real processes, real files, exit codes.
symfm6d_add_test(symfm6d_apps_tests
  SOURCES apps_test.cc pipeline_test.cc layouts_test.cc bench_test.cc learning_test.cc
  DEPS symfm6d_eval nlohmann_json::nlohmann_json)
add_dependencies(symfm6d_apps_tests symfm6d_pose_demo symfm6d_bench symfm6d_generate
                 symfm6d_train symfm6d_eval_app symfm6d_infer symfm6d_dataset symfm6d_objects)
target_compile_definitions(symfm6d_apps_tests PRIVATE SYMFM6D_APPS_DIR="${PROJECT_BINARY_DIR}/apps")

# Data-parallel training through symfm6d_train (2 processes on loopback).
symfm6d_add_test(symfm6d_distributed_app_tests
  SOURCES distributed_test.cc
  DEPS symfm6d_distributed
  TORCH)
add_dependencies(symfm6d_distributed_app_tests symfm6d_generate symfm6d_train)
target_compile_definitions(symfm6d_distributed_app_tests PRIVATE
  SYMFM6D_APPS_DIR="${PROJECT_BINARY_DIR}/apps")

# symfm6d_export of a trained run, checked against the C++ model in the test process.
symfm6d_add_test(symfm6d_export_app_tests
  SOURCES export_test.cc
  DEPS symfm6d_engine nlohmann_json::nlohmann_json
  TORCH)
add_dependencies(symfm6d_export_app_tests symfm6d_generate symfm6d_train symfm6d_export)
target_compile_definitions(symfm6d_export_app_tests PRIVATE
  SYMFM6D_APPS_DIR="${PROJECT_BINARY_DIR}/apps")

# The formatting check is part of the suite.
add_test(NAME format_check COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/format.sh --check)

# The malformed-input corpus of tests/malformed/ through the same apps (one test, ~2 min).
symfm6d_add_test(symfm6d_malformed_tests
  SOURCES malformed_test.cc
  DEPS symfm6d_mesh nlohmann_json::nlohmann_json)
add_dependencies(symfm6d_malformed_tests symfm6d_generate symfm6d_train symfm6d_eval_app
                 symfm6d_infer symfm6d_dataset symfm6d_export)
target_compile_definitions(symfm6d_malformed_tests PRIVATE
  SYMFM6D_APPS_DIR="${PROJECT_BINARY_DIR}/apps")
