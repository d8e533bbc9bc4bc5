#include "symfm6d/mesh/keypoints.h"

#include "symfm6d/core/check.h"
#include "symfm6d/mesh/builtin_objects.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/mesh/test_meshes.h"

namespace symfm6d::mesh {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("symfm6d_keypoints_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(FpsKeypoints, EightSpreadPointsOnTheSurface) {
  const Mesh cube = testing::MakeCube(0.1, false, Eigen::Vector3d(0.01, 0.02, 0.03));
  const ObjectKeypoints kps = FpsKeypoints(cube, 8, 5000, 3);
  ASSERT_EQ(kps.keypoints.cols(), 8);
  EXPECT_TRUE(kps.centre.isApprox(Eigen::Vector3d(0.01, 0.02, 0.03), 1e-12));
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d rel = (kps.keypoints.col(i) - kps.centre).cwiseAbs();
    EXPECT_NEAR(rel.maxCoeff(), 0.05, 1e-12);  // On a face of the cube.
    for (int j = 0; j < i; ++j) {
      // FPS on a cube spreads 8 points towards the corners: far apart.
      EXPECT_GT((kps.keypoints.col(i) - kps.keypoints.col(j)).norm(), 0.06);
    }
  }
  EXPECT_TRUE(kps.keypoints.isApprox(FpsKeypoints(cube, 8, 5000, 3).keypoints));
  EXPECT_THROW(FpsKeypoints(cube, 8, 4, 3), core::Error);
}

TEST(FpsKeypoints, ReferenceFilesRoundTrip) {
  const fs::path dir = TempDir("files");
  BuiltinOptions options;
  options.texture_size = 32;
  const BuiltinObject bowl = BuiltinObjectById(13, options);
  const ObjectKeypoints kps = FpsKeypoints(bowl.mesh);
  WriteKeypointFiles((dir / "kps").string(), "024_bowl", kps);
  const Eigen::Matrix3Xd back = ReadPointsTxt((dir / "kps" / "024_bowl_8_kps.txt").string());
  ASSERT_EQ(back.cols(), 8);
  EXPECT_LE((back - kps.keypoints).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::Matrix3Xd corners = ReadPointsTxt((dir / "kps" / "024_bowl_corners.txt").string());
  ASSERT_EQ(corners.cols(), 8);
  EXPECT_LE((corners - kps.corners).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::Matrix3Xd centre = ReadPointsTxt((dir / "kps" / "024_bowl_center.txt").string());
  EXPECT_LE((centre.col(0) - corners.rowwise().mean()).norm(), 1e-9);
  std::ofstream((dir / "bad.txt").string()) << "0 0 0\n1 2\n";
  try {
    ReadPointsTxt((dir / "bad.txt").string());
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.txt:2"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(BopModelsInfo, RoundTripsThroughTheBopReader) {
  BuiltinOptions options;
  options.texture_size = 32;
  options.segments = 24;
  std::map<int, geometry::BopModelInfo> models;
  std::vector<BuiltinObject> objects = BuiltinObjects(options);
  for (BuiltinObject& extra : ExtraSymmetricObjects(options)) objects.push_back(std::move(extra));
  for (const BuiltinObject& object : objects) {
    geometry::ObjectSymmetry symmetry = object.symmetry;
    // A translated axis exercises the mm conversion of offsets and translations.
    if (object.id == 22) {
      for (auto& c : symmetry.continuous) c.offset = Eigen::Vector3d(0.001, -0.002, 0.003);
    }
    models[object.id] = ComputeBopModelInfo(object.mesh, symmetry);
  }
  const fs::path dir = TempDir("info");
  const std::string path = (dir / "models" / "models_info.json").string();
  WriteBopModelsInfo(path, models);
  const std::map<int, geometry::BopModelInfo> back = geometry::ReadBopModelsInfo(path);
  ASSERT_EQ(back.size(), models.size());
  for (const auto& [id, info] : models) {
    SCOPED_TRACE(id);
    const geometry::BopModelInfo& b = back.at(id);
    EXPECT_NEAR(b.diameter_mm, info.diameter_mm, 1e-9);
    EXPECT_LE((b.min_mm - info.min_mm).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LE((b.size_mm - info.size_mm).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_EQ(b.symmetry.discrete.size(), info.symmetry.discrete.size());
    for (size_t k = 0; k < b.symmetry.discrete.size(); ++k) {
      EXPECT_LE((b.symmetry.discrete[k].ToMatrix4() - info.symmetry.discrete[k].ToMatrix4())
                    .cwiseAbs()
                    .maxCoeff(),
                1e-9);
    }
    ASSERT_EQ(b.symmetry.continuous.size(), info.symmetry.continuous.size());
    for (size_t k = 0; k < b.symmetry.continuous.size(); ++k) {
      EXPECT_LE((b.symmetry.continuous[k].axis - info.symmetry.continuous[k].axis).norm(), 1e-9);
      EXPECT_LE((b.symmetry.continuous[k].offset - info.symmetry.continuous[k].offset).norm(),
                1e-12);
    }
  }
  // Diameter and size in mm: the wood block is 90 × 90 × 200 mm.
  EXPECT_NEAR(models.at(16).size_mm.z(), 200.0, 1e-9);
  EXPECT_NEAR(models.at(16).diameter_mm, std::sqrt(90.0 * 90 * 2 + 200.0 * 200), 1e-9);
  // Non-symmetric objects carry no symmetry keys, as in BOP.
  std::ifstream file(path);
  const std::string json((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const size_t obj1 = json.find("\"1\""), obj2 = json.find("\"2\"");
  EXPECT_EQ(json.substr(obj1, obj2 - obj1).find("symmetries"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace symfm6d::mesh
