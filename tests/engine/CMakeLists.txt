symfm6d_add_test(symfm6d_engine_tests
  SOURCES checkpoint_test.cc lr_schedule_test.cc trainer_test.cc pose_estimation_test.cc experiment_test.cc
  DEPS symfm6d_engine
  TORCH)
