symfm6d_add_test(symfm6d_render_tests
  SOURCES rasterizer_test.cc scene_test.cc bop_writer_test.cc ycb_writer_test.cc
          keypoints_test.cc physics_test.cc
  DEPS symfm6d_render)
