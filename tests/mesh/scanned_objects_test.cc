#include "symfm6d/mesh/scanned_objects.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <set>

#include "tests/mesh/scans.h"

namespace symfm6d::mesh {
namespace {

// A latitude-longitude ellipsoid with semi-axes (a, b, c) about `centre`, in arbitrary units:
// 2·n·(n − 1) faces; the pole rings repeat one point, so 2·n faces at the poles have zero area,
// and one vertex no face uses is appended.
Mesh Ellipsoid(int n, const Eigen::Vector3d& semi, const Eigen::Vector3d& centre) {
  Mesh mesh;
  const int rings = n, ring = n;
  mesh.vertices.resize(3, rings * ring + 1);
  for (int i = 0; i < rings; ++i) {
    const double theta = M_PI * i / (rings - 1);
    const double sin_theta = i == 0 || i == rings - 1 ? 0.0 : std::sin(theta);  // Exact poles.
    for (int j = 0; j < ring; ++j) {
      const double phi = 2 * M_PI * j / ring;
      mesh.vertices.col(i * ring + j) =
          centre + semi.cwiseProduct(Eigen::Vector3d(sin_theta * std::cos(phi),
                                                     sin_theta * std::sin(phi), std::cos(theta)));
    }
  }
  mesh.vertices.col(rings * ring) = centre + Eigen::Vector3d(0, 0, 10 * semi.z());
  std::vector<Eigen::Vector3i> faces;
  for (int i = 0; i + 1 < rings; ++i) {
    for (int j = 0; j < ring; ++j) {
      const int a = i * ring + j, b = i * ring + (j + 1) % ring, c = b + ring, d = a + ring;
      // Counter-clockwise seen from outside (theta grows downwards from +z).
      faces.emplace_back(a, d, c);
      faces.emplace_back(a, c, b);
    }
  }
  mesh.faces.resize(3, static_cast<Eigen::Index>(faces.size()));
  for (size_t f = 0; f < faces.size(); ++f) mesh.faces.col(f) = faces[f];
  return mesh;
}

int AtlasCell(const Eigen::Vector2d& uv) {
  return std::min(2, static_cast<int>(uv.x() * 3)) + 3 * std::min(1, static_cast<int>(uv.y() * 2));
}

TEST(ScannedObjects, PrepareScanCentresScalesDecimatesAndTextures) {
  // 80k faces in "millimetres", off-centre, longest side 300 along y.
  const Mesh raw = Ellipsoid(200, {60, 150, 40}, {500, -20, 7});
  ASSERT_GT(raw.num_faces(), 79000);
  ScanOptions options;
  options.size_m = 0.15;
  const Mesh mesh = PrepareScan(raw, "ellipsoid", options);
  EXPECT_NO_THROW(mesh.Check("prepared"));
  const BoundingBox box = ComputeBoundingBox(mesh);
  EXPECT_LT(box.centre().norm(), 1e-3 * 0.15);
  // Clustering moves vertices inwards by under a cell (about 2 mm here).
  EXPECT_NEAR(box.size().maxCoeff(), 0.15, 0.004);
  EXPECT_NEAR(box.size().y() / box.size().x(), 2.5, 0.1);
  EXPECT_LE(mesh.num_faces(), options.max_faces);
  EXPECT_GT(mesh.num_faces(), options.max_faces / 2);
  // Normals point outwards, the faces too, nearly all.
  ASSERT_TRUE(mesh.has_normals());
  int inward = 0;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    EXPECT_NEAR(mesh.normals.col(v).norm(), 1, 1e-9);
    inward += mesh.normals.col(v).dot(mesh.vertices.col(v)) < 0;
  }
  // Vertex clustering folds a few faces where cells cut slivers (under 1 % here), which can turn
  // the odd vertex normal.
  EXPECT_LE(inward, 0.001 * mesh.num_vertices());
  inward = 0;
  const Eigen::Matrix3Xd face_normals = FaceNormals(mesh);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d centroid =
        (mesh.vertices.col(mesh.faces(0, f)) + mesh.vertices.col(mesh.faces(1, f)) +
         mesh.vertices.col(mesh.faces(2, f))) /
        3;
    inward += face_normals.col(f).dot(centroid) < 0;
  }
  EXPECT_LT(inward, 0.01 * mesh.num_faces());
  // Textured: one atlas chart per face (all three corners in one cell), the chart of the axis
  // its normal is closest to; every vertex used.
  ASSERT_TRUE(mesh.has_texture());
  EXPECT_EQ(mesh.texture.rows, options.texture_size);
  EXPECT_EQ(mesh.texture.type(), CV_8UC3);
  std::vector<bool> used(mesh.num_vertices(), false);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int cell = AtlasCell(mesh.uvs.col(mesh.faces(0, f)));
    for (int k = 0; k < 3; ++k) {
      used[mesh.faces(k, f)] = true;
      const Eigen::Vector2d uv = mesh.uvs.col(mesh.faces(k, f));
      EXPECT_TRUE(uv.minCoeff() > 0 && uv.maxCoeff() < 1);
      EXPECT_EQ(AtlasCell(uv), cell);
    }
    int axis = 0;
    face_normals.col(f).cwiseAbs().maxCoeff(&axis);
    EXPECT_EQ(cell, 2 * axis + (face_normals(axis, f) < 0 ? 1 : 0));
  }
  EXPECT_EQ(std::count(used.begin(), used.end(), false), 0);
}

TEST(ScannedObjects, TextureHasStructureAndIsDeterministicPerName) {
  const Mesh raw = Ellipsoid(40, {1, 2, 3}, {0, 0, 0});
  ScanOptions options;
  options.texture_size = 256;
  const Mesh a = PrepareScan(raw, "a", options), again = PrepareScan(raw, "a", options);
  const Mesh b = PrepareScan(raw, "b", options);
  EXPECT_EQ(cv::norm(a.texture, again.texture, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a.texture, b.texture, cv::NORM_L1) / a.texture.total(), 10);
  cv::Scalar mean, stddev;
  cv::meanStdDev(a.texture, mean, stddev);
  for (int c = 0; c < 3; ++c) EXPECT_GT(stddev[c], 15) << "channel " << c;
  // Without decimation the geometry is the input's, scaled: a small mesh keeps all its faces
  // that have an area (none at the poles).
  EXPECT_EQ(a.num_faces(), raw.num_faces() - 2 * 40);
  options.add_texture = false;
  EXPECT_FALSE(PrepareScan(raw, "a", options).has_texture());
}

TEST(ScannedObjects, ClusteringMergesPerCell) {
  const Mesh raw = PrepareScan(Ellipsoid(100, {1, 1, 1}, {0, 0, 0}), "sphere", {});
  const Mesh coarse = ClusterVertices(raw, 0.02);
  EXPECT_NO_THROW(coarse.Check("coarse"));
  EXPECT_LT(coarse.num_faces(), raw.num_faces() / 4);
  EXPECT_GT(coarse.num_faces(), 100);
  EXPECT_FALSE(coarse.has_uvs());
  // No vertex farther than a cell diagonal from the sphere of radius 0.06.
  for (int v = 0; v < coarse.num_vertices(); ++v) {
    EXPECT_NEAR(coarse.vertices.col(v).norm(), 0.06, 0.02 * std::sqrt(3.0));
  }
  // One cell holding the whole mesh: every face collapses.
  EXPECT_EQ(ClusterVertices(raw, 1.0).num_faces(), 0);
  const Mesh fit = DecimateToFaces(raw, 2000);
  EXPECT_LE(fit.num_faces(), 2000);
  EXPECT_GT(fit.num_faces(), 1000);
  EXPECT_EQ(DecimateToFaces(raw, raw.num_faces()).num_faces(), raw.num_faces());
}

TEST(ScannedObjects, RejectsBadInput) {
  ScanOptions options;
  options.size_m = 0;
  EXPECT_THROW(PrepareScan(Ellipsoid(10, {1, 1, 1}, {0, 0, 0}), "x", options), core::Error);
  options = {};
  options.max_faces = 10;
  EXPECT_THROW(options.Check(), core::Error);
  Mesh flat = Ellipsoid(10, {1, 1, 1}, {0, 0, 0});
  flat.vertices.setZero();
  try {
    PrepareScan(flat, "flat_scan");
    ADD_FAILURE() << "no error for a mesh without area";
  } catch (const core::Error& error) {
    EXPECT_NE(std::string(error.what()).find("flat_scan"), std::string::npos) << error.what();
  }
  try {
    LoadScannedObjects("/nonexistent/scans");
    ADD_FAILURE() << "no error for a missing folder";
  } catch (const core::Error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("/nonexistent/scans"), std::string::npos) << message;
    EXPECT_NE(message.find("fetch_scans.sh"), std::string::npos) << message;
  }
}

TEST(ScannedObjects, LoadsTheFetchedScans) {
  for (const std::string& file : testing::ScanFiles()) {
    const std::string missing = testing::MissingScan(file);
    ASSERT_TRUE(missing.empty()) << missing;
  }
  ScanOptions options;
  options.texture_size = 128;
  const std::vector<ModelEntry> scans = LoadScannedObjects(testing::ScansDir(), 25, options);
  ASSERT_EQ(scans.size(), 3u);
  const char* names[] = {"armadillo", "bunny", "chinese_dragon"};
  for (size_t i = 0; i < scans.size(); ++i) {
    SCOPED_TRACE(names[i]);
    EXPECT_EQ(scans[i].name, names[i]);
    EXPECT_EQ(scans[i].id, 25 + static_cast<int>(i));
    EXPECT_TRUE(scans[i].symmetry.empty());
    EXPECT_NO_THROW(scans[i].mesh.Check(names[i]));
    EXPECT_TRUE(scans[i].mesh.has_texture());
    EXPECT_LE(scans[i].mesh.num_faces(), options.max_faces);
    EXPECT_GT(scans[i].mesh.num_faces(), 9000);
    const BoundingBox box = ComputeBoundingBox(scans[i].mesh);
    EXPECT_NEAR(box.size().maxCoeff(), options.size_m, 0.003);
    EXPECT_LT(box.centre().norm(), 0.002);
  }
}

}  // namespace
}  // namespace symfm6d::mesh
