// Small meshes for the mesh tests.
#pragma once

#include "symfm6d/mesh/mesh.h"

#include <opencv2/imgproc.hpp>

namespace symfm6d::mesh::testing {

/// A cube of edge `edge` (metres) centred at `centre`, 24 vertices (4 per face, so sharp normals
/// and per-face UVs) in the order of first use by its 12 faces (as a reader returns them), with
/// a 64×32 texture of coloured cells when `textured`.
inline Mesh MakeCube(double edge = 0.1,
                     bool textured = true,
                     const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
  const Eigen::Vector3d n[6] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  const Eigen::Vector3d u[6] = {{0, 1, 0}, {0, 0, 1}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  Mesh mesh;
  mesh.vertices.resize(3, 24);
  mesh.uvs.resize(2, 24);
  mesh.faces.resize(3, 12);
  const double corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int f = 0; f < 6; ++f) {
    const Eigen::Vector3d v = n[f].cross(u[f]);
    for (int k = 0; k < 4; ++k) {
      mesh.vertices.col(4 * f + k) =
          centre + 0.5 * edge * (n[f] + corner[k][0] * u[f] + corner[k][1] * v);
      mesh.uvs.col(4 * f + k) = Eigen::Vector2d(((f % 3) + 0.1 + 0.8 * (corner[k][0] + 1) / 2) / 3,
                                                ((f / 3) + 0.1 + 0.8 * (corner[k][1] + 1) / 2) / 2);
    }
    mesh.faces.col(2 * f) = Eigen::Vector3i(4 * f, 4 * f + 1, 4 * f + 2);
    mesh.faces.col(2 * f + 1) = Eigen::Vector3i(4 * f, 4 * f + 2, 4 * f + 3);
  }
  ComputeVertexNormals(mesh);
  if (textured) {
    mesh.texture = cv::Mat(32, 48, CV_8UC3);
    for (int y = 0; y < 32; ++y) {
      for (int x = 0; x < 48; ++x) {
        mesh.texture.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 5, y * 7, (x * y) % 256);
      }
    }
  }
  return mesh;
}

}  // namespace symfm6d::mesh::testing
