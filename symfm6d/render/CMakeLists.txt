# Synthetic multi-view scenes: the CPU z-buffer rasterizer, object placement on a table, camera
# rigs and the BOP, YCB-Video and MV-YCB writers. No torch.
symfm6d_add_library(symfm6d_render
  SOURCES rasterizer.cc scene.cc rig.cc generator.cc bop_writer.cc ycb_writer.cc
          keypoints.cc
  DEPS symfm6d_mesh symfm6d_io symfm6d_geometry symfm6d_core symfm6d::opencv
       nlohmann_json::nlohmann_json yaml-cpp)
