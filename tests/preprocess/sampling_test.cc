#include "symfm6d/preprocess/sampling.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/symmetry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <optional>
#include <set>
#include <vector>

namespace symfm6d::preprocess {
namespace {

TEST(SampleViewPixels, RandomSubsetWithoutRepeats) {
  std::vector<int32_t> valid(5000);
  std::iota(valid.begin(), valid.end(), 100);
  std::mt19937_64 rng(1);
  PointSamplingOptions options;
  options.points_per_view = 1280;
  const auto chosen = SampleViewPixels(valid, options, rng);
  ASSERT_TRUE(chosen.has_value());
  ASSERT_EQ(chosen->size(), 1280u);
  EXPECT_EQ(std::set<int32_t>(chosen->begin(), chosen->end()).size(), 1280u);
  EXPECT_FALSE(std::is_sorted(chosen->begin(), chosen->end()));  // Shuffled.
  for (int32_t p : *chosen) EXPECT_TRUE(p >= 100 && p < 5100);
}

// Every valid pixel is equally likely to be chosen: 20,000 draws of 10 of 50 pixels choose each
// 4,000 times, give or take 4 standard deviations (57).
TEST(SampleViewPixels, EveryPixelIsEquallyLikely) {
  std::vector<int32_t> valid(50);
  std::iota(valid.begin(), valid.end(), 0);
  PointSamplingOptions options;
  options.points_per_view = 10;
  options.min_points = 1;
  std::mt19937_64 rng(6);
  std::vector<int> count(50, 0);
  for (int draw = 0; draw < 20000; ++draw) {
    const std::optional<std::vector<int32_t>> chosen = SampleViewPixels(valid, options, rng);
    ASSERT_TRUE(chosen.has_value());
    for (const int32_t p : *chosen) ++count[p];
  }
  for (int p = 0; p < 50; ++p) EXPECT_NEAR(count[p], 4000, 230) << "pixel " << p;
}

TEST(SampleViewPixels, WrapPadsWhenThereAreFewValidPixels) {
  std::vector<int32_t> valid(500);
  std::iota(valid.begin(), valid.end(), 0);
  std::mt19937_64 rng(2);
  PointSamplingOptions options;
  options.points_per_view = 1280;
  const auto chosen = SampleViewPixels(valid, options, rng);
  ASSERT_TRUE(chosen.has_value());
  std::vector<int> count(500, 0);
  for (int32_t p : *chosen) ++count[p];
  // 1280 = 2·500 + 280: the first 280 pixels three times, the others twice.
  EXPECT_EQ(count[0], 3);
  EXPECT_EQ(count[279], 3);
  EXPECT_EQ(count[280], 2);
  EXPECT_EQ(count[499], 2);
}

TEST(SampleViewPixels, TooFewValidPixelsIsRejectedAndSeedRepeats) {
  std::vector<int32_t> valid(399);
  std::iota(valid.begin(), valid.end(), 0);
  std::mt19937_64 rng(3);
  EXPECT_FALSE(SampleViewPixels(valid, PointSamplingOptions(), rng).has_value());
  valid.resize(20000);
  std::iota(valid.begin(), valid.end(), 0);
  std::mt19937_64 a(9), b(9);
  EXPECT_EQ(*SampleViewPixels(valid, PointSamplingOptions(), a),
            *SampleViewPixels(valid, PointSamplingOptions(), b));
  PointSamplingOptions bad;
  bad.points_per_view = 0;
  EXPECT_THROW(SampleViewPixels(valid, bad, a), core::Error);
}

ObjectTarget MakeObject(int class_id, const Eigen::Vector3d& t, bool symmetric) {
  ObjectTarget object;
  object.class_id = class_id;
  object.cam0_from_obj = geometry::Rigid3d(
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix(), t);
  object.keypoints_in_obj = 0.05 * Eigen::Matrix3Xd::Random(3, 8);
  object.centre_in_obj = Eigen::Vector3d(0.001, 0.002, 0.003);
  if (symmetric) {
    geometry::ObjectSymmetry sym;
    sym.continuous.push_back({Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero()});
    object.symmetries = geometry::SymmetryHypotheses(sym, 16);
  }
  return object;
}

TEST(ComputePointTargets, PointMinusOffsetIsTheKeypoint) {
  const std::vector<ObjectTarget> objects = {MakeObject(3, {0.1, 0, 0.8}, false),
                                             MakeObject(13, {-0.1, 0.05, 0.9}, true)};
  const Eigen::Matrix3Xf points = Eigen::Matrix3Xf::Random(3, 6);
  const std::vector<int32_t> object_of_point = {0, 1, -1, 1, 0, -1};
  const PointTargets t = ComputePointTargets(points, object_of_point, objects, 16);
  EXPECT_EQ(t.labels, (std::vector<int32_t>{3, 13, 0, 13, 3, 0}));
  for (int i = 0; i < 6; ++i) {
    const int o = object_of_point[i];
    if (o < 0) {
      EXPECT_EQ(t.kp_offsets.row(i).cwiseAbs().sum(), 0.f);
      continue;
    }
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f kp =
          (objects[o].cam0_from_obj * Eigen::Vector3d(objects[o].keypoints_in_obj.col(k)))
              .cast<float>();
      const Eigen::Vector3f recovered =
          points.col(i) - t.kp_offsets.block<1, 3>(i, 3 * k).transpose();
      EXPECT_LT((recovered - kp).norm(), 1e-6);
    }
    const Eigen::Vector3f centre =
        (objects[o].cam0_from_obj * objects[o].centre_in_obj).cast<float>();
    EXPECT_LT((points.col(i) - t.ctr_offsets.row(i).transpose() - centre).norm(), 1e-6);
  }
  EXPECT_EQ(t.object_of_point, object_of_point);
  ASSERT_EQ(t.hypothesis_targets.size(), 2u);
  EXPECT_EQ(t.HypothesesOf(0), 1);   // Non-symmetric: the identity only.
  EXPECT_EQ(t.HypothesesOf(1), 16);  // Continuous axis: 16 hypotheses.
}

TEST(ComputePointTargets, HypothesesAreTheKeypointsMovedByEachSymmetry) {
  const std::vector<ObjectTarget> objects = {MakeObject(13, {0, 0, 0.7}, true)};
  const Eigen::Matrix3Xf points = Eigen::Matrix3Xf::Random(3, 2);
  const PointTargets t = ComputePointTargets(points, {0, 0}, objects, 16);
  for (int s = 0; s < 16; ++s) {
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d moved =
          objects[0].cam0_from_obj *
          (objects[0].symmetries[s] * Eigen::Vector3d(objects[0].keypoints_in_obj.col(k)));
      EXPECT_LT((t.hypothesis_targets[0].col(s * 9 + k) - moved.cast<float>()).norm(), 1e-6)
          << s << " " << k;
    }
    const Eigen::Vector3d centre =
        objects[0].cam0_from_obj * (objects[0].symmetries[s] * objects[0].centre_in_obj);
    EXPECT_LT((t.hypothesis_targets[0].col(s * 9 + 8) - centre.cast<float>()).norm(), 1e-6);
  }
  // Hypothesis 0 is the plain target.
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3f plain = t.kp_offsets.block<1, 3>(1, 3 * k).transpose();
    EXPECT_EQ(Eigen::Vector3f(points.col(1) - t.hypothesis_targets[0].col(k)), plain);
  }
}

TEST(ComputePointTargets, InconsistentInputsAreErrors) {
  const std::vector<ObjectTarget> objects = {MakeObject(13, {0, 0, 0.7}, true)};
  const Eigen::Matrix3Xf points = Eigen::Matrix3Xf::Random(3, 2);
  EXPECT_THROW(ComputePointTargets(points, {0}, objects, 16), core::Error);
  EXPECT_THROW(ComputePointTargets(points, {0, 1}, objects, 16), core::Error);
  EXPECT_THROW(ComputePointTargets(points, {0, 0}, objects, 8), core::Error);  // 16 > 8 slots.
}

}  // namespace
}  // namespace symfm6d::preprocess
