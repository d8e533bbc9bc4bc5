#include "symfm6d/io/bop_results.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/io/io_test_util.h"

namespace symfm6d::io {
namespace {

using geometry::Rigid3d;
using testing_util::ExpectErrorWith;
using testing_util::TestDir;
using testing_util::WriteText;

std::vector<BopResult> ExampleResults() {
  std::vector<BopResult> results;
  for (int k = 0; k < 5; ++k) {
    BopResult result;
    result.scene_id = 48 + k / 3;
    result.im_id = 1 + k / 2;
    result.obj_id = 1 + 4 * k;
    result.score = 0.9 - 0.123456789012345 * k;
    result.cam_from_obj = Rigid3d::AxisAngle(Eigen::Vector3d(0.3, -1, 0.2 * k), 0.4 + k) *
                          Rigid3d(Eigen::Matrix3d::Identity(),
                                  Eigen::Vector3d(0.0123456789 * k, -0.05, 0.7654321987654));
    result.time_s = k < 2 ? 0.3456789 : -1;
    results.push_back(result);
  }
  return results;
}

void ExpectSame(const std::vector<BopResult>& actual,
                const std::vector<BopResult>& expected,
                double tolerance) {
  ASSERT_EQ(actual.size(), expected.size());
  for (size_t i = 0; i < actual.size(); ++i) {
    SCOPED_TRACE("result " + std::to_string(i));
    EXPECT_EQ(actual[i].scene_id, expected[i].scene_id);
    EXPECT_EQ(actual[i].im_id, expected[i].im_id);
    EXPECT_EQ(actual[i].obj_id, expected[i].obj_id);
    EXPECT_NEAR(actual[i].score, expected[i].score, tolerance);
    EXPECT_NEAR(actual[i].time_s, expected[i].time_s, tolerance);
    EXPECT_LT((actual[i].cam_from_obj.rotation() - expected[i].cam_from_obj.rotation())
                  .cwiseAbs()
                  .maxCoeff(),
              tolerance);
    EXPECT_LT((actual[i].cam_from_obj.translation() - expected[i].cam_from_obj.translation())
                  .cwiseAbs()
                  .maxCoeff(),
              tolerance);
  }
}

TEST(BopResultsTest, RoundTripsThroughAFile) {
  const std::string path = TestDir() + "/method_ycbv-test.csv";
  const std::vector<BopResult> results = ExampleResults();
  WriteBopResultsCsv(path, results);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  ExpectSame(ReadBopResultsCsv(path), results, 1e-9);
}

TEST(BopResultsTest, WritesTheHeaderAndMillimetres) {
  BopResult result;
  result.scene_id = 48;
  result.im_id = 7;
  result.obj_id = 13;
  result.score = 0.5;
  result.cam_from_obj = Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, -0.02, 0.8));
  result.time_s = 1.25;
  EXPECT_EQ(BopResultsCsv({result}),
            "scene_id,im_id,obj_id,score,R,t,time\n"
            "48,7,13,0.5,1 0 0 0 1 0 0 0 1,10 -20 800,1.25\n");
  EXPECT_EQ(BopResultsCsv({}), "scene_id,im_id,obj_id,score,R,t,time\n");
}

// Lines as bop_toolkit's inout.save_bop_results writes them (Python str of floats), with an
// R rounded to 6 digits, CRLF line ends and a trailing empty line.
TEST(BopResultsTest, ReadsAFileInBopToolkitStyle) {
  const std::string path = TestDir() + "/cosypose_ycbv-test.csv";
  WriteText(path,
            "scene_id,im_id,obj_id,score,R,t,time\r\n"
            "48,1,1,0.9876,1.0 0.0 0.0 0.0 1.0 0.0 0.0 0.0 1.0,12.5 -30.0 812.25,0.35\r\n"
            "48,1,14,0.5,0.0 -1.0 0.0 1.0 0.0 0.0 0.0 0.0 1.0,-1.5e1 2 700,0.35\r\n"
            "49,3,20,1,0.707107 -0.707107 0 0.707107 0.707107 0 0 0 1,0 0 1000,-1\r\n"
            "\r\n");
  const std::vector<BopResult> results = ReadBopResultsCsv(path);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(results[0].scene_id, 48);
  EXPECT_EQ(results[0].im_id, 1);
  EXPECT_EQ(results[0].obj_id, 1);
  EXPECT_DOUBLE_EQ(results[0].score, 0.9876);
  EXPECT_NEAR(results[0].cam_from_obj.translation().x(), 0.0125, 1e-15);
  EXPECT_NEAR(results[0].cam_from_obj.translation().z(), 0.81225, 1e-15);
  EXPECT_DOUBLE_EQ(results[0].time_s, 0.35);
  EXPECT_EQ(results[1].obj_id, 14);
  EXPECT_NEAR(results[1].cam_from_obj.rotation()(0, 1), -1.0, 1e-12);
  EXPECT_NEAR(results[1].cam_from_obj.translation().x(), -0.015, 1e-15);
  EXPECT_EQ(results[2].time_s, -1);
  // The rounded R is projected onto an exact rotation.
  const Eigen::Matrix3d& R = results[2].cam_from_obj.rotation();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(R(0, 0), std::sqrt(0.5), 1e-6);
}

TEST(BopResultsTest, AllowsSpacesAroundFields) {
  const std::vector<BopResult> results = ParseBopResultsCsv(
      " scene_id, im_id, obj_id, score, R, t, time\n"
      " 1 , 2 , 3 , 0.5 ,  1 0 0 0 1 0 0 0 1 , 1 2 3 , -1 \n",
      "spaces.csv");
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].obj_id, 3);
  EXPECT_NEAR(results[0].cam_from_obj.translation().z(), 0.003, 1e-15);
}

constexpr const char* kHeader = "scene_id,im_id,obj_id,score,R,t,time\n";
constexpr const char* kGoodLine = "1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 2 3,0.1\n";

// The text of a file whose line 3 is `bad_line`.
std::string WithBadLine3(const std::string& bad_line) {
  return std::string(kHeader) + kGoodLine + bad_line + "\n" + kGoodLine;
}

TEST(BopResultsTest, MalformedLinesNameTheFileAndLine) {
  const std::string dir = TestDir();
  const struct {
    std::string line;
    std::string message;
  } cases[] = {
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 2 3", "6 comma-separated fields, expected 7"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 2 3,0.1,7", "8 comma-separated fields, expected 7"},
      {"1,x,3,0.5,1 0 0 0 1 0 0 0 1,1 2 3,0.1", "im_id 'x' is not an integer"},
      {"1,2,3.5,0.5,1 0 0 0 1 0 0 0 1,1 2 3,0.1", "obj_id '3.5' is not an integer"},
      {"1,2,3,abc,1 0 0 0 1 0 0 0 1,1 2 3,0.1", "score 'abc' is not a number"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0,1 2 3,0.1", "R has 8 numbers, expected 9"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1 0,1 2 3,0.1", "R has 10 numbers, expected 9"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 q,1 2 3,0.1", "R 'q' is not a number"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1.1,1 2 3,0.1", "not a rotation"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 -1,1 2 3,0.1", "det = -1"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 2,0.1", "t has 2 numbers, expected 3"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 2 3 4,0.1", "t has 4 numbers, expected 3"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 nan 3,0.1", "t 'nan' is not finite"},
      {"1,2,3,inf,1 0 0 0 1 0 0 0 1,1 2 3,0.1", "score 'inf' is not finite"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 2 3,", "time is empty"},
      {"1,2,3,0.5,1 0 0 0 1 0 0 0 1,1 2 3,0.1s", "time '0.1s' is not a number"},
  };
  int index = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.line);
    const std::string path = dir + "/bad" + std::to_string(index++) + ".csv";
    WriteText(path, WithBadLine3(c.line));
    ExpectErrorWith([&] { ReadBopResultsCsv(path); }, {path, "line 3", c.message});
  }
}

// Rotations stored with six decimals (as BOP files hold them) and perturbed by 1e-3 and 1e-2 are
// projected onto the nearest rotation and counted; 0.1 away, or a reflection, is refused.
TEST(BopResultsTest, RoundedRotationsAreProjectedAndCountedFarOnesRefused) {
  const Eigen::Matrix3d exact =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  auto line = [&](const Eigen::Matrix3d& R) {
    char text[400];
    std::snprintf(text, sizeof(text),
                  "1,2,3,0.5,%.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f,1 2 3,0.1\n", R(0, 0),
                  R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
    return std::string(text);
  };
  Eigen::Matrix3d small = exact, large = exact;
  small(0, 1) += 1e-3;
  large(1, 2) += 1e-2;
  geometry::RotationRepairs repairs;
  const std::vector<BopResult> results = ParseBopResultsCsv(
      std::string(kHeader) + line(exact) + line(small) + line(large), "rounded.csv", &repairs);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(repairs.read, 3);
  EXPECT_EQ(repairs.projected, 2);  // The six-decimal exact rotation is within 1e-4.
  EXPECT_GT(repairs.max_deviation, 5e-3);
  EXPECT_LT(repairs.max_deviation, 2e-2);
  EXPECT_NE(repairs.Summary().find("2 of 3 rotations were projected"), std::string::npos);
  for (const BopResult& r : results) {
    const Eigen::Matrix3d& R = r.cam_from_obj.rotation();
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT((R - exact).cwiseAbs().maxCoeff(), 1e-2);  // Near the rotation that was meant.
  }
  Eigen::Matrix3d far = exact, reflection = exact;
  far(2, 0) += 0.1;
  reflection.col(0) *= -1;
  ExpectErrorWith([&] { ParseBopResultsCsv(std::string(kHeader) + line(far), "far.csv"); },
                  {"far.csv", "line 2", "not a rotation"});
  ExpectErrorWith(
      [&] {
        ParseBopResultsCsv(std::string(kHeader) + kGoodLine + line(reflection), "mirror.csv");
      },
      {"mirror.csv", "line 3", "not a rotation", "det = -"});
}

TEST(BopResultsTest, MissingHeaderNamesTheExpectedHeader) {
  const std::string path = TestDir() + "/no_header.csv";
  WriteText(path, kGoodLine);
  ExpectErrorWith([&] { ReadBopResultsCsv(path); },
                  {path, "line 1", "expected the header 'scene_id,im_id,obj_id,score,R,t,time'"});
  WriteText(path, "\n\n");
  ExpectErrorWith([&] { ReadBopResultsCsv(path); }, {path, "scene_id,im_id,obj_id,score,R,t,time"});
  ExpectErrorWith([&] { ReadBopResultsCsv(path + ".missing"); }, {path, "does not exist"});
}

TEST(BopResultsTest, WritingRejectsInconsistentTimesAndNonFiniteValues) {
  std::vector<BopResult> results = ExampleResults();
  results[1].time_s = 0.5;  // Same image as results[0], 0.3456789 s.
  const std::string path = TestDir() + "/bad.csv";
  ExpectErrorWith([&] { WriteBopResultsCsv(path, results); },
                  {path, "results 0 and 1", "one time per image"});
  EXPECT_FALSE(std::filesystem::exists(path));
  results = ExampleResults();
  results[2].score = std::nan("");
  ExpectErrorWith([&] { BopResultsCsv(results); }, {"result 2", "score"});
  results = ExampleResults();
  results[3].obj_id = -1;
  ExpectErrorWith([&] { BopResultsCsv(results); }, {"result 3", "negative id"});
}

}  // namespace
}  // namespace symfm6d::io
