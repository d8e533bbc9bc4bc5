// Helpers of the render tests: a closed box mesh with flat normals and a per-test folder.
#pragma once

#include "symfm6d/mesh/mesh.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace symfm6d::render::testing_util {

/// A box of size sx × sy × sz metres centred at the origin: 6 faces of 4 own vertices (flat
/// normals), 12 triangles counter-clockwise seen from outside, per-face UVs covering [0, 1]².
inline mesh::Mesh MakeBox(double sx, double sy, double sz) {
  mesh::Mesh box;
  box.vertices.resize(3, 24);
  box.normals.resize(3, 24);
  box.uvs.resize(2, 24);
  box.faces.resize(3, 12);
  const Eigen::Vector3d half(sx / 2, sy / 2, sz / 2);
  int v = 0, f = 0;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      const Eigen::Vector3d n = sign * Eigen::Vector3d::Unit(axis);
      const Eigen::Vector3d a = Eigen::Vector3d::Unit((axis + 1) % 3);
      const Eigen::Vector3d b = n.cross(a);  // a × b = n.
      const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        const Eigen::Vector3d p = n + c[0] * a + c[1] * b;
        box.vertices.col(v) = p.cwiseProduct(half);
        box.normals.col(v) = n;
        box.uvs.col(v) = Eigen::Vector2d((c[0] + 1) / 2, (c[1] + 1) / 2);
        ++v;
      }
      box.faces.col(f++) = Eigen::Vector3i(v - 4, v - 3, v - 2);
      box.faces.col(f++) = Eigen::Vector3i(v - 4, v - 2, v - 1);
    }
  }
  return box;
}

/// An empty folder unique to the running test under testing::TempDir().
inline std::string TestDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "symfm6d_render" /
                                    (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace symfm6d::render::testing_util
