symfm6d_add_test(symfm6d_losses_tests
  SOURCES losses_test.cc
  DEPS symfm6d_losses
  TORCH)
