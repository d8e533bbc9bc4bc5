symfm6d_add_test(symfm6d_io_tests
  SOURCES image_io_test.cc ycb_meta_test.cc ycb_test.cc bop_test.cc mvycb_test.cc bop_results_test.cc plot_test.cc
  DEPS symfm6d_io ZLIB::ZLIB)
