#include "symfm6d/mesh/mesh.h"

#include "symfm6d/core/check.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "tests/mesh/test_meshes.h"

namespace symfm6d::mesh {
namespace {

TEST(Mesh, CheckRejectsBrokenMeshes) {
  Mesh empty;
  EXPECT_THROW(empty.Check(), core::Error);
  Mesh cube = testing::MakeCube();
  EXPECT_NO_THROW(cube.Check());
  Mesh no_faces = cube;
  no_faces.faces.resize(3, 0);
  EXPECT_THROW(no_faces.Check(), core::Error);
  Mesh bad_index = cube;
  bad_index.faces(1, 3) = 24;
  EXPECT_THROW(bad_index.Check(), core::Error);
  Mesh texture_without_uvs = cube;
  texture_without_uvs.uvs.resize(2, 0);
  EXPECT_THROW(texture_without_uvs.Check(), core::Error);
  Mesh nan = cube;
  nan.vertices(0, 0) = NAN;
  try {
    nan.Check("my_model");
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("my_model"), std::string::npos);
  }
}

TEST(Mesh, BoundingBoxAndCornersInFfb6dOrder) {
  const Mesh cube = testing::MakeCube(0.1, false, Eigen::Vector3d(1, 2, 3));
  const BoundingBox box = ComputeBoundingBox(cube);
  EXPECT_TRUE(box.centre().isApprox(Eigen::Vector3d(1, 2, 3), 1e-12));
  EXPECT_TRUE(box.size().isApprox(Eigen::Vector3d::Constant(0.1), 1e-12));
  const Eigen::Matrix<double, 3, 8> corners = box.Corners();
  EXPECT_TRUE(corners.col(0).isApprox(box.min));
  EXPECT_TRUE(corners.col(7).isApprox(box.max));
  EXPECT_NEAR(corners(2, 1), box.max.z(), 1e-12);  // [min_x, min_y, max_z].
  EXPECT_NEAR(corners(0, 4), box.max.x(), 1e-12);  // [max_x, min_y, min_z].
  EXPECT_TRUE(corners.rowwise().mean().isApprox(box.centre(), 1e-12));
}

TEST(Mesh, AreaNormalsOfACube) {
  Mesh cube = testing::MakeCube(0.2);
  EXPECT_NEAR(SurfaceArea(cube), 6 * 0.04, 1e-12);
  const Eigen::Matrix3Xd face_normals = FaceNormals(cube);
  for (int f = 0; f < cube.num_faces(); ++f) {
    const Eigen::Vector3d centroid =
        (cube.vertices.col(cube.faces(0, f)) + cube.vertices.col(cube.faces(1, f)) +
         cube.vertices.col(cube.faces(2, f))) /
        3;
    EXPECT_GT(face_normals.col(f).dot(centroid), 0) << "face " << f << " points inwards";
  }
  ComputeVertexNormals(cube);
  for (int i = 0; i < cube.num_vertices(); ++i) {
    // Each vertex belongs to one face only: its normal is that face's axis.
    EXPECT_NEAR(cube.normals.col(i).cwiseAbs().maxCoeff(), 1.0, 1e-12);
    EXPECT_GT(cube.normals.col(i).dot(cube.vertices.col(i)), 0);
  }
}

TEST(Mesh, SubdivideLongEdgesKeepsTheSurfaceWithShortEdges) {
  const Mesh cube = testing::MakeCube(0.2);
  const Mesh fine = SubdivideLongEdges(cube, 0.03);
  EXPECT_NO_THROW(fine.Check());
  EXPECT_NEAR(SurfaceArea(fine), SurfaceArea(cube), 1e-12);
  EXPECT_FALSE(fine.has_uvs());
  for (int f = 0; f < fine.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const double edge =
          (fine.vertices.col(fine.faces(k, f)) - fine.vertices.col(fine.faces((k + 1) % 3, f)))
              .norm();
      EXPECT_LE(edge, 0.03 + 1e-12);
    }
  }
  // Every vertex lies on the cube's surface, and the cube's corners are among them.
  int corners = 0;
  for (int i = 0; i < fine.num_vertices(); ++i) {
    const Eigen::Vector3d p = fine.vertices.col(i);
    EXPECT_NEAR(p.cwiseAbs().maxCoeff(), 0.1, 1e-12) << p.transpose();
    if ((p.cwiseAbs().array() > 0.1 - 1e-12).all()) ++corners;
  }
  EXPECT_EQ(corners, 8);
  // Positions are merged: no two vertices coincide, and the density is roughly uniform (each
  // face of the cube gets the same number of vertices strictly inside it).
  std::set<std::tuple<double, double, double>> unique;
  std::map<int, int> inside;  // axis * 2 + side → vertices strictly inside that face
  for (int i = 0; i < fine.num_vertices(); ++i) {
    const Eigen::Vector3d p = fine.vertices.col(i);
    unique.insert({p.x(), p.y(), p.z()});
    int on = 0, face = -1;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(std::abs(p[a]) - 0.1) < 1e-12) {
        ++on;
        face = 2 * a + (p[a] > 0 ? 1 : 0);
      }
    }
    if (on == 1) ++inside[face];
  }
  EXPECT_EQ(unique.size(), static_cast<size_t>(fine.num_vertices()));
  ASSERT_EQ(inside.size(), 6u);
  for (const auto& [face, count] : inside) EXPECT_EQ(count, inside.begin()->second) << face;
  EXPECT_GT(fine.num_vertices(), 6 * 30);
  // Already short enough: the same faces.
  EXPECT_EQ(SubdivideLongEdges(cube, 1.0).num_faces(), cube.num_faces());
  EXPECT_THROW(SubdivideLongEdges(cube, 0), core::Error);
}

TEST(Mesh, DiameterExactAndLargeSets) {
  EXPECT_NEAR(Diameter(testing::MakeCube(0.1)), 0.1 * std::sqrt(3.0), 1e-12);
  // A large noisy ellipsoid: the candidate search must agree with the exact maximum.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  Eigen::Matrix3Xd points(3, 7000);
  for (int i = 0; i < points.cols(); ++i) {
    Eigen::Vector3d p(normal(rng), normal(rng), normal(rng));
    points.col(i) =
        p.normalized().cwiseProduct(Eigen::Vector3d(0.1, 0.06, 0.03)) * (1 + 0.01 * normal(rng));
  }
  const double exact = Diameter(points, 100000);
  const double fast = Diameter(points, 5000);
  EXPECT_LE(fast, exact + 1e-15);
  EXPECT_NEAR(fast, exact, 1e-4 * exact);
  EXPECT_THROW(Diameter(Eigen::Matrix3Xd(3, 0)), core::Error);
}

TEST(Mesh, SurfaceSamplesAreUniformOnTheSurface) {
  // A box of faces with different areas: each face gets its share of the samples.
  Mesh box = testing::MakeCube(1.0);
  box.vertices.row(0) *= 0.2;  // 0.2 × 1 × 1.
  const SurfaceSamples samples = SampleSurface(box, 20000, 7);
  ASSERT_EQ(samples.points.cols(), 20000);
  ASSERT_EQ(samples.uvs.cols(), 20000);
  int on_x_faces = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p = samples.points.col(i);
    const bool on_x = std::abs(std::abs(p.x()) - 0.1) < 1e-12;
    const bool on_y = std::abs(std::abs(p.y()) - 0.5) < 1e-12;
    const bool on_z = std::abs(std::abs(p.z()) - 0.5) < 1e-12;
    ASSERT_TRUE(on_x || on_y || on_z) << p.transpose();
    on_x_faces += on_x;
    EXPECT_GT(samples.normals.col(i).dot(p), 0);
  }
  // Area share of the two x faces: 2 / (2 + 4 · 0.2) = 0.714.
  EXPECT_NEAR(on_x_faces / 20000.0, 2.0 / 2.8, 0.015);
  const SurfaceSamples again = SampleSurface(box, 100, 7);
  EXPECT_TRUE(again.points.isApprox(SampleSurface(box, 100, 7).points));
  EXPECT_THROW(SampleSurface(box, 0, 1), core::Error);
}

TEST(Mesh, TextureLookupIsBilinearWithVUp) {
  cv::Mat texture(2, 2, CV_8UC3);
  texture.at<cv::Vec3b>(0, 0) = cv::Vec3b(0, 0, 0);      // Top-left: v = 1.
  texture.at<cv::Vec3b>(0, 1) = cv::Vec3b(100, 0, 0);    // Top-right.
  texture.at<cv::Vec3b>(1, 0) = cv::Vec3b(0, 200, 0);    // Bottom-left: v = 0.
  texture.at<cv::Vec3b>(1, 1) = cv::Vec3b(100, 200, 0);  // Bottom-right.
  EXPECT_TRUE(SampleTexture(texture, 0.25, 0.25).isApprox(Eigen::Vector3d(0, 200, 0)));
  EXPECT_TRUE(SampleTexture(texture, 0.75, 0.75).isApprox(Eigen::Vector3d(100, 0, 0)));
  EXPECT_TRUE(SampleTexture(texture, 0.5, 0.5).isApprox(Eigen::Vector3d(50, 100, 0)));
}

TEST(Mesh, CompactVerticesOrdersByFirstUseAndDropsUnused) {
  Mesh mesh = testing::MakeCube(0.1);
  // Reverse the vertex order and add an unreferenced vertex.
  Mesh shuffled = mesh;
  shuffled.vertices.resize(3, 25);
  shuffled.uvs.resize(2, 25);
  shuffled.normals.resize(3, 25);
  for (int i = 0; i < 24; ++i) {
    shuffled.vertices.col(23 - i) = mesh.vertices.col(i);
    shuffled.uvs.col(23 - i) = mesh.uvs.col(i);
    shuffled.normals.col(23 - i) = mesh.normals.col(i);
  }
  shuffled.vertices.col(24).setConstant(9);
  shuffled.uvs.col(24).setZero();
  shuffled.normals.col(24) = Eigen::Vector3d::UnitZ();
  shuffled.faces = 23 - mesh.faces.array();
  const Mesh compact = CompactVertices(shuffled);
  EXPECT_EQ(compact.num_vertices(), 24);
  EXPECT_TRUE(compact.vertices.isApprox(mesh.vertices));
  EXPECT_TRUE(compact.uvs.isApprox(mesh.uvs));
  EXPECT_EQ(compact.faces, mesh.faces);
}

TEST(Mesh, TransformMovesVerticesAndRotatesNormals) {
  Mesh cube = testing::MakeCube(0.1, false);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t(0.1, 0.2, 0.3);
  Mesh moved = cube;
  TransformMesh(moved, R, t);
  EXPECT_TRUE(moved.vertices.col(5).isApprox(R * cube.vertices.col(5) + t));
  EXPECT_TRUE(moved.normals.col(5).isApprox(R * cube.normals.col(5)));
}

}  // namespace
}  // namespace symfm6d::mesh
