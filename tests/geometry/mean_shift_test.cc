#include "symfm6d/geometry/mean_shift.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace symfm6d::geometry {
namespace {

// Gaussian blobs (σ in metres) plus uniform outliers in a cube of edge `outlier_extent`.
Eigen::Matrix3Xf MakeVotes(const std::vector<Eigen::Vector3f>& centres,
                           const std::vector<int>& counts,
                           float sigma,
                           int outliers,
                           float outlier_extent,
                           uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, sigma);
  std::uniform_real_distribution<float> uniform(-0.5f * outlier_extent, 0.5f * outlier_extent);
  int total = outliers;
  for (int c : counts) total += c;
  Eigen::Matrix3Xf votes(3, total);
  int k = 0;
  for (size_t b = 0; b < centres.size(); ++b) {
    for (int i = 0; i < counts[b]; ++i) {
      votes.col(k++) = centres[b] + Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
    }
  }
  for (int i = 0; i < outliers; ++i)
    votes.col(k++) = Eigen::Vector3f(uniform(rng), uniform(rng), uniform(rng));
  return votes;
}

double Jaccard(std::vector<int32_t> a, std::vector<int32_t> b) {
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  std::vector<int32_t> common;
  std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
  return static_cast<double>(common.size()) /
         static_cast<double>(a.size() + b.size() - common.size());
}

TEST(MeanShift, SingleClusterWithOutliersMatchesExactWithin1mm) {
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const Eigen::Matrix3Xf votes =
        MakeVotes({Eigen::Vector3f(0.05f, -0.02f, 0.7f)}, {800}, 0.012f, 80, 0.6f, seed);
    const MeanShiftResult exact = MeanShiftExact(votes);
    const MeanShiftResult fast = MeanShift(votes);
    ASSERT_FALSE(fast.modes.empty());
    EXPECT_LT((fast.modes[0].position - exact.modes[0].position).norm(), 1e-3) << "seed " << seed;
    EXPECT_GT(Jaccard(fast.modes[0].inliers, exact.modes[0].inliers), 0.97) << "seed " << seed;
    EXPECT_LT((fast.modes[0].position - Eigen::Vector3f(0.05f, -0.02f, 0.7f)).norm(), 3e-3);
  }
}

TEST(MeanShift, SkewedClusterMatchesExactWithin1mm) {
  // Two overlapping blobs 3 cm apart merge into one asymmetric mode.
  const Eigen::Matrix3Xf votes = MakeVotes(
      {Eigen::Vector3f(0, 0, 0.5f), Eigen::Vector3f(0.03f, 0, 0.5f)}, {600, 250}, 0.01f, 0, 0.f, 7);
  const MeanShiftResult exact = MeanShiftExact(votes);
  const MeanShiftResult fast = MeanShift(votes);
  EXPECT_LT((fast.modes[0].position - exact.modes[0].position).norm(), 1e-3);
}

TEST(MeanShift, ReturnsEveryModeStrongestFirst) {
  const Eigen::Vector3f a(0.f, 0.f, 0.8f), b(0.15f, 0.02f, 0.8f);
  const Eigen::Matrix3Xf votes = MakeVotes({a, b}, {500, 300}, 0.01f, 0, 0.f, 11);
  const MeanShiftResult exact = MeanShiftExact(votes);
  const MeanShiftResult fast = MeanShift(votes);
  ASSERT_GE(fast.modes.size(), 2u);
  ASSERT_GE(exact.modes.size(), 2u);
  for (int m = 0; m < 2; ++m) {
    EXPECT_LT((fast.modes[m].position - exact.modes[m].position).norm(), 1e-3) << "mode " << m;
  }
  EXPECT_LT((fast.modes[0].position - a).norm(), 3e-3);
  EXPECT_LT((fast.modes[1].position - b).norm(), 3e-3);
  EXPECT_GE(fast.modes[0].support(), 490);
  EXPECT_GE(fast.modes[1].support(), 290);
  // Every vote belongs to exactly one mode.
  int64_t total = 0;
  for (const MeanShiftMode& mode : fast.modes) total += mode.support();
  EXPECT_EQ(total, votes.cols());
}

TEST(MeanShift, EmptyAndBadInput) {
  EXPECT_TRUE(MeanShift(Eigen::Matrix3Xf(3, 0)).modes.empty());
  Eigen::Matrix3Xf votes = Eigen::Matrix3Xf::Zero(3, 4);
  votes(0, 2) = NAN;
  EXPECT_THROW(MeanShift(votes), core::Error);
  EXPECT_THROW(MeanShiftExact(votes), core::Error);
  MeanShiftOptions options;
  options.bandwidth = 0;
  try {
    MeanShift(Eigen::Matrix3Xf::Zero(3, 4), options);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bandwidth"), std::string::npos);
  }
}

TEST(MeanShift, IdenticalVotesGiveThatPoint) {
  Eigen::Matrix3Xf votes(3, 50);
  votes.colwise() = Eigen::Vector3f(0.1f, 0.2f, 0.3f);
  const MeanShiftResult fast = MeanShift(votes);
  ASSERT_EQ(fast.modes.size(), 1u);
  EXPECT_LT((fast.modes[0].position - Eigen::Vector3f(0.1f, 0.2f, 0.3f)).norm(), 1e-6);
  EXPECT_EQ(fast.modes[0].support(), 50);
}

}  // namespace
}  // namespace symfm6d::geometry
