# Synthetic multi-view scenes: the CPU z-buffer rasterizer, object placement on a table (Bullet
# physics or the simple placer), camera rigs and the BOP, YCB-Video and MV-YCB writers. No torch.
# Bullet ships no CMake config on Debian; pkg-config finds it (its headers stay in physics.cc).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
symfm6d_add_library(symfm6d_render
  SOURCES rasterizer.cc scene.cc rig.cc generator.cc bop_writer.cc ycb_writer.cc
          keypoints.cc physics.cc
  DEPS symfm6d_mesh symfm6d_io symfm6d_geometry symfm6d_core symfm6d::opencv
       nlohmann_json::nlohmann_json yaml-cpp)
target_link_libraries(symfm6d_render PRIVATE PkgConfig::BULLET)
