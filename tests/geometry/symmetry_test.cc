#include "symfm6d/geometry/symmetry.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "tests/testing/eigen_matchers.h"

namespace symfm6d::geometry {
namespace {

using symfm6d::testing::EigenNear;

ObjectSymmetry ContinuousZ(const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  ObjectSymmetry s;
  s.continuous.push_back({Eigen::Vector3d::UnitZ(), offset});
  return s;
}

// formats_metrics.md TV7.
TEST(SymmetryTransformsBop, CountsOfTheWorkedExample) {
  EXPECT_EQ(SymmetryTransformsBop(ContinuousZ(), 0.01).size(), 315u);
  ObjectSymmetry with_flip = ContinuousZ();
  with_flip.AddRotational({Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), 2});
  EXPECT_EQ(SymmetryTransformsBop(with_flip, 0.01).size(), 630u);
  ObjectSymmetry box;
  box.AddRotational({Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(), 4});
  EXPECT_EQ(SymmetryTransformsBop(box, 0.01).size(), 4u);
  EXPECT_EQ(SymmetryTransformsBop(ObjectSymmetry(), 0.01).size(), 1u);
}

TEST(SymmetryTransformsBop, ContinuousStepsAndOffsetOfTheWorkedExample) {
  const std::vector<Rigid3d> t =
      SymmetryTransformsBop(ContinuousZ(Eigen::Vector3d(10, 0, 0)), 0.01);
  EXPECT_THAT(t[0].ToMatrix4(), EigenNear(Eigen::Matrix4d::Identity(), 1e-12));
  EXPECT_NEAR(RotationAngleDegrees(t[1].rotation(), t[0].rotation()), 1.142857143, 1e-8);
  EXPECT_NEAR(t[157].translation().x(), 19.99950267, 1e-7);
  EXPECT_NEAR(t[157].translation().y(), -0.09973145, 1e-7);
  EXPECT_NEAR(t[157].translation().z(), 0.0, 1e-12);
}

TEST(SymmetryHypotheses, GroupSizesOfKnownShapes) {
  EXPECT_EQ(SymmetryHypotheses(ContinuousZ(), 16).size(), 16u);
  ObjectSymmetry four;
  four.AddRotational({Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(), 4});
  EXPECT_EQ(SymmetryHypotheses(four).size(), 4u);
  ObjectSymmetry klein;  // Two perpendicular 2-fold axes: {I, Rx180, Ry180, Rz180}.
  klein.AddRotational({Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), 2});
  klein.AddRotational({Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero(), 2});
  EXPECT_EQ(SymmetryHypotheses(klein).size(), 4u);
  ObjectSymmetry can = ContinuousZ();  // A plain can: continuous z plus a flip.
  can.AddRotational({Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), 2});
  EXPECT_EQ(SymmetryHypotheses(can, 16).size(), 32u);
  EXPECT_EQ(SymmetryHypotheses(ObjectSymmetry()).size(), 1u);
}

TEST(SymmetryHypotheses, RotationsAboutTheAxisThroughTheCentre) {
  const Eigen::Vector3d centre(0, 0.01, 0.02);
  const std::vector<Rigid3d> h = SymmetryHypotheses(ContinuousZ(centre), 4);
  ASSERT_EQ(h.size(), 4u);
  for (const Rigid3d& s : h) {
    EXPECT_THAT(s * centre, EigenNear(centre, 1e-12));  // The axis is fixed.
  }
  EXPECT_NEAR(RotationAngleDegrees(h[1].rotation(), Eigen::Matrix3d::Identity()), 90.0, 1e-9);
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

const char* kHeader =
    "obj,rot1_x,rot1_y,rot1_z,rot2_x,rot2_y,rot2_z,rot3_x,rot3_y,rot3_z,n_rot1,n_rot2,n_rot3,"
    "refl1_x,refl1_y,refl1_z,refl2_x,refl2_y,refl2_z,refl3_x,refl3_y,refl3_z,ctr_x,ctr_y,ctr_z\n";

TEST(ReadReferenceSymmetries, ReadsTheYcbStyleFile) {
  const std::string nan9 = "nan,nan,nan,nan,nan,nan,nan,nan,nan";
  const std::string path = WriteFile(
      "symmetries.txt",
      std::string(kHeader) + "002_master_chef_can,nan,nan,nan,nan,nan,nan,nan,nan,nan,0,0,0," +
          nan9 + ",nan,nan,nan\n" +
          "024_bowl, 0.0033, -0.0067, 0.99997,nan,nan,nan,nan,nan,nan,INF,0,0," + nan9 +
          ",0,0,0\n" + "036_wood_block,0,0,1,nan,nan,nan,nan,nan,nan,4,0,0," + nan9 + ",0,0,0\n" +
          "061_foam_brick,0,1,0,nan,nan,nan,nan,nan,nan,4,0,0," + nan9 +
          ",1.8e-4,-4.1e-5,8.36e-3\n");
  const auto table = ReadReferenceSymmetries(path);
  ASSERT_EQ(table.size(), 4u);
  EXPECT_TRUE(table.at("002_master_chef_can").empty());
  ASSERT_EQ(table.at("024_bowl").continuous.size(), 1u);
  EXPECT_NEAR(table.at("024_bowl").continuous[0].axis.norm(), 1.0, 1e-12);
  EXPECT_EQ(table.at("036_wood_block").discrete.size(), 3u);
  EXPECT_EQ(SymmetryHypotheses(table.at("024_bowl"), 16).size(), 16u);
  const Eigen::Vector3d brick_centre(1.8e-4, -4.1e-5, 8.36e-3);
  for (const Rigid3d& s : table.at("061_foam_brick").discrete) {
    EXPECT_THAT(s * brick_centre, EigenNear(brick_centre, 1e-12));
  }
}

// The reference's own file: the row of 036_wood_block has 24 cells for 25 columns. pandas, which
// the reference reads it with, fills the missing trailing cell with NaN; so does the reader here.
TEST(ReadReferenceSymmetries, ShortRowsAreFilledWithEmptyCells) {
  const std::string nan9 = "nan,nan,nan,nan,nan,nan,nan,nan,nan";
  const std::string path =
      WriteFile("short_row.txt", std::string(kHeader) +
                                     "036_wood_block,0,0,1,nan,nan,nan,nan,nan,nan,4,0,0," + nan9 +
                                     ",0,0\n" + "040_large_marker,0,0,1\n");
  const auto table = ReadReferenceSymmetries(path);
  ASSERT_EQ(table.size(), 2u);
  // Three quarter turns about z through the origin (ctr_z is missing: no centre).
  EXPECT_EQ(table.at("036_wood_block").discrete.size(), 3u);
  for (const Rigid3d& s : table.at("036_wood_block").discrete) {
    EXPECT_THAT(s.translation(), EigenNear(Eigen::Vector3d::Zero(), 1e-12));
  }
  // Only the object and an axis without an order: no symmetry.
  EXPECT_TRUE(table.at("040_large_marker").empty());
}

TEST(ReadReferenceSymmetries, MalformedFilesNameFileLineAndProblem) {
  const std::string nan9 = "nan,nan,nan,nan,nan,nan,nan,nan,nan";
  auto expect_error = [](const std::string& path, const std::string& fragment) {
    try {
      ReadReferenceSymmetries(path);
      FAIL() << "no throw for " << path;
    } catch (const core::Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error(WriteFile("s1.txt", std::string(kHeader) +
                                       "bowl,nan,nan,nan,nan,nan,nan,nan,nan,"
                                       "nan,0,0,0," +
                                       nan9 + ",0,0,0,7\n"),
               "s1.txt:2: 26 columns, header has 25");
  expect_error(
      WriteFile("s2.txt", std::string(kHeader) + "bowl,0,0,x1,nan,nan,nan,nan,nan,nan,INF,0,0," +
                              nan9 + ",0,0,0\n"),
      "'x1' is not a number");
  expect_error(
      WriteFile("s3.txt", std::string(kHeader) + "bowl,nan,nan,nan,nan,nan,nan,nan,nan,nan,4,0,0," +
                              nan9 + ",0,0,0\n"),
      "rot1 is not a finite non-zero axis");
  expect_error(WriteFile("s4.txt", "obj,rot1_x\n"), "no column 'rot1_y'");
  expect_error(::testing::TempDir() + "/missing_symmetries.txt", "cannot open");
}

TEST(ParseBopModelsInfo, ReadsDiscreteAndContinuousInMetres) {
  const std::string json = R"({
    "1": {"diameter": 172.063, "min_x": -51.0, "min_y": -51.0, "min_z": -70.0,
          "size_x": 102.0, "size_y": 102.0, "size_z": 140.0,
          "symmetries_continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 10]}]},
    "16": {"diameter": 237.3,
           "symmetries_discrete": [[-1, 0, 0, 0,  0, -1, 0, 0,  0, 0, 1, 4,  0, 0, 0, 1]]},
    "2": {"diameter": 269.6}
  })";
  const auto info = ParseBopModelsInfo(json, "models_info.json");
  ASSERT_EQ(info.size(), 3u);
  EXPECT_DOUBLE_EQ(info.at(1).diameter_mm, 172.063);
  EXPECT_DOUBLE_EQ(info.at(1).size_mm.z(), 140.0);
  ASSERT_EQ(info.at(1).symmetry.continuous.size(), 1u);
  EXPECT_DOUBLE_EQ(info.at(1).symmetry.continuous[0].offset.z(), 0.010);
  ASSERT_EQ(info.at(16).symmetry.discrete.size(), 1u);
  EXPECT_DOUBLE_EQ(info.at(16).symmetry.discrete[0].translation().z(), 0.004);
  EXPECT_TRUE(info.at(2).symmetry.empty());
}

TEST(ParseBopModelsInfo, BadRecordsAreErrorsNamingTheObject) {
  auto expect_error = [](const std::string& json, const std::string& fragment) {
    try {
      ParseBopModelsInfo(json, "models_info.json");
      FAIL() << "no throw for " << json;
    } catch (const core::Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("{", "invalid JSON");
  expect_error(R"({"3": {"size_x": 1}})", "object \"3\": missing or non-numeric 'diameter'");
  expect_error(R"({"x": {"diameter": 1}})", "not an integer object id");
  expect_error(R"({"4": {"diameter": 1, "symmetries_discrete": [[1,0,0,0, 0,1,0,0, 0,0,1,0]]}})",
               "must be 16 numbers");
  expect_error(
      R"({"5": {"diameter": 1, "symmetries_discrete": [[2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]]}})",
      "symmetries_discrete[0]: not a rotation");
  expect_error(
      R"({"6": {"diameter": 1, "symmetries_continuous": [{"axis": [0,0,0], "offset": [0,0,0]}]}})",
      "axis is zero");
  expect_error(R"({"7": {"diameter": "big"}})", "diameter");
}

}  // namespace
}  // namespace symfm6d::geometry
