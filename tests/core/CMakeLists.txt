symfm6d_add_test(symfm6d_core_tests
  SOURCES check_test.cc progress_test.cc random_test.cc timer_test.cc logging_test.cc file_io_test.cc text_test.cc
  DEPS symfm6d_core Eigen3::Eigen)
