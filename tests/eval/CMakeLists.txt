symfm6d_add_test(symfm6d_eval_tests
  SOURCES pose_error_test.cc matching_test.cc auc_test.cc report_test.cc paired_test.cc
  DEPS symfm6d_eval)
