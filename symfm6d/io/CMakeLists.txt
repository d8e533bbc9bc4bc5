# matio ships no CMake config on Debian; pkg-config finds it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

symfm6d_add_library(symfm6d_io
  SOURCES image_io.cc text_io.cc ycb_meta.cc ycb.cc bop.cc mvycb.cc bop_results.cc plot.cc
          dataset_format.cc
  DEPS symfm6d_geometry symfm6d::opencv nlohmann_json::nlohmann_json yaml-cpp PkgConfig::MATIO
       ZLIB::ZLIB)
