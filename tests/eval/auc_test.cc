#include "symfm6d/eval/auc.h"

#include "symfm6d/core/check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace symfm6d::eval {
namespace {

using ::testing::HasSubstr;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <typename F>
std::string ThrownMessage(F&& f) {
  try {
    f();
  } catch (const core::Error& error) {
    return error.what();
  }
  return "<no symfm6d::core::Error thrown>";
}

// formats_metrics.md §3.2 closed form for distinct finite errors u_1 < … < u_m <= max:
// AUC = 100/max · [Σ_j (u_j − u_{j−1})·j/n + (max − u_m)·m/n].
double ClosedFormAucWithoutTies(std::vector<double> errors, double max_threshold) {
  const double n = static_cast<double>(errors.size());
  std::vector<double> u;
  for (double e : errors) {
    if (e <= max_threshold) u.push_back(e);
  }
  std::sort(u.begin(), u.end());
  if (u.empty()) return 0.0;
  double area = 0, previous = 0;
  for (size_t j = 0; j < u.size(); ++j) {
    area += (u[j] - previous) * static_cast<double>(j + 1) / n;
    previous = u[j];
  }
  area += (max_threshold - u.back()) * static_cast<double>(u.size()) / n;
  return 100.0 * area / max_threshold;
}

TEST(YcbAuc, Tv1WorkedExample) {
  const std::vector<double> errors{0.01, 0.02, 0.03, 0.2, kInf};
  EXPECT_NEAR(YcbAuc(errors), 54.0, 1e-9);
  EXPECT_NEAR(AccuracyBelow(errors), 20.0, 1e-12);
}

TEST(YcbAuc, Tv3TiesAndZeros) {
  EXPECT_NEAR(YcbAuc({0.05, 0.05}), 75.0, 1e-9);
  EXPECT_NEAR(YcbAuc({0.01, 0.09}), 95.0, 1e-9);
  EXPECT_NEAR(AccuracyBelow({0.01, 0.09}), 50.0, 1e-12);
  EXPECT_NEAR(YcbAuc({0, 0, 0, 0}), 100.0, 1e-9);
}

TEST(YcbAuc, OrderOfTheErrorsDoesNotMatter) {
  EXPECT_NEAR(YcbAuc({kInf, 0.2, 0.03, 0.01, 0.02}), 54.0, 1e-9);
}

TEST(YcbAuc, AllInfiniteIsZero) {
  EXPECT_EQ(YcbAuc({kInf, kInf, kInf}), 0.0);
  EXPECT_EQ(YcbAuc({0.2, 0.5}), 0.0);  // > 0.1 becomes inf.
  EXPECT_EQ(AccuracyBelow({kInf, 0.5}), 0.0);
}

TEST(YcbAuc, ErrorAtTheMaximumCountsAndAboveDoesNot) {
  // 0.1 is kept (strict > for the inf step): mrec = [0, 0.1, 0.1], area 0.1·1/1.
  EXPECT_NEAR(YcbAuc({0.1}), 100.0, 1e-9);
  EXPECT_EQ(YcbAuc({0.1 + 1e-12}), 0.0);
}

TEST(YcbAuc, MatchesClosedFormOnRandomErrors) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> uniform(0.0, 0.15);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> errors(5 + 37 * trial);
    for (double& e : errors) e = uniform(rng);
    errors.push_back(kInf);
    EXPECT_NEAR(YcbAuc(errors), ClosedFormAucWithoutTies(errors, 0.1), 1e-9) << trial;
  }
}

TEST(YcbAuc, MaxThresholdScalesTheRange) {
  // In millimetres with max 100: same curve as TV1 in metres.
  EXPECT_NEAR(YcbAuc({10, 20, 30, 200, kInf}, 100.0), 54.0, 1e-9);
  EXPECT_NEAR(AccuracyBelow({10, 20, 30, 200, kInf}, 20.0, 100.0), 20.0, 1e-12);
}

TEST(YcbAuc, EmptyNanNegativeAndBadThresholdThrow) {
  EXPECT_THAT(ThrownMessage([] { YcbAuc({}); }), HasSubstr("empty"));
  EXPECT_THAT(ThrownMessage([] { YcbAuc({0.01, kNaN}); }), HasSubstr("errors[1] is NaN"));
  EXPECT_THAT(ThrownMessage([] { YcbAuc({-0.01}); }), HasSubstr("negative"));
  EXPECT_THROW(YcbAuc({0.01}, 0.0), core::Error);
  EXPECT_THROW(YcbAuc({0.01}, kNaN), core::Error);
}

TEST(AccuracyBelow, IsStrictAndCountsMissedObjects) {
  EXPECT_EQ(AccuracyBelow({0.02}), 0.0);
  EXPECT_EQ(AccuracyBelow({0.0199999}), 100.0);
  EXPECT_NEAR(AccuracyBelow({0.0, 0.019, 0.02, kInf}), 50.0, 1e-12);
  EXPECT_NEAR(AccuracyBelow({0.01, 0.03, 0.05}, 0.04), 200.0 / 3.0, 1e-12);
}

TEST(AccuracyBelow, EmptyAndNanThrow) {
  EXPECT_THAT(ThrownMessage([] { AccuracyBelow({}); }), HasSubstr("empty"));
  EXPECT_THAT(ThrownMessage([] { AccuracyBelow({kNaN}); }), HasSubstr("errors[0] is NaN"));
  EXPECT_THROW(AccuracyBelow({0.01}, -1.0), core::Error);
}

// Two classes: 2 (ADD) and 13 (symmetric, ADD-S). Hand computation (VOCap, n counts inf):
//   class 2  ADD-S [.005, .03, inf]: (.005·1 + .025·2 + .07·2)/3 / .1 = 65.0;      <2cm 1/3
//            ADD   [.01, .05, inf]:  (.01·1 + .04·2 + .05·2)/3 / .1 = 63.333…;     <2cm 1/3
//   class 13 ADD-S [.01, .05]:       (.01·.5 + .04·1 + .05·1) / .1  = 95.0;        <2cm 1/2
//            (ADD [.2 → inf, .08] is not used: class 13 is symmetric.)
//   All ADD-S [.005, .01, .03, .05, inf]: .005·.2 + .005·.4 + .02·.6 + .02·.8 + .05·.8 = .071
//            → 71.0; <2cm 2/5
//   All ADD(-S) [.01, .01, .05, .05, inf]: .01·.2 + .04·.6 + .05·.8 = .066 → 66.0; <2cm 2/5
std::vector<InstanceErrors> TwoClassExample() {
  return {{2, 0.01, 0.005}, {13, 0.2, 0.01}, {2, 0.05, 0.03}, {13, 0.08, 0.05}, {2, kInf, kInf}};
}

TEST(SummarizeMetrics, HandComputedTwoClassExample) {
  const MetricSummary summary = SummarizeMetrics(TwoClassExample(), {13});
  ASSERT_EQ(summary.per_class.size(), 2u);

  const MetricRow& c2 = summary.per_class.at(2);
  EXPECT_NEAR(c2.adds_auc, 65.0, 1e-9);
  EXPECT_NEAR(c2.add_or_adds_auc, 190.0 / 3.0, 1e-9);
  EXPECT_NEAR(c2.adds_below, 100.0 / 3.0, 1e-9);
  EXPECT_NEAR(c2.add_or_adds_below, 100.0 / 3.0, 1e-9);
  EXPECT_EQ(c2.num_instances, 3);

  const MetricRow& c13 = summary.per_class.at(13);
  EXPECT_NEAR(c13.adds_auc, 95.0, 1e-9);
  EXPECT_NEAR(c13.add_or_adds_auc, 95.0, 1e-9);
  EXPECT_NEAR(c13.adds_below, 50.0, 1e-9);
  EXPECT_NEAR(c13.add_or_adds_below, 50.0, 1e-9);
  EXPECT_EQ(c13.num_instances, 2);

  EXPECT_NEAR(summary.all.adds_auc, 71.0, 1e-9);
  EXPECT_NEAR(summary.all.add_or_adds_auc, 66.0, 1e-9);
  EXPECT_NEAR(summary.all.adds_below, 40.0, 1e-9);
  EXPECT_NEAR(summary.all.add_or_adds_below, 40.0, 1e-9);
  EXPECT_EQ(summary.all.num_instances, 5);

  EXPECT_NEAR(summary.mean_over_classes.adds_auc, (65.0 + 95.0) / 2, 1e-9);
  EXPECT_NEAR(summary.mean_over_classes.add_or_adds_auc, (190.0 / 3.0 + 95.0) / 2, 1e-9);
  EXPECT_NEAR(summary.mean_over_classes.adds_below, (100.0 / 3.0 + 50.0) / 2, 1e-9);
  EXPECT_NEAR(summary.mean_over_classes.add_or_adds_below, (100.0 / 3.0 + 50.0) / 2, 1e-9);
  EXPECT_EQ(summary.mean_over_classes.num_instances, 5);
}

TEST(SummarizeMetrics, SymmetricListChangesOnlyAddOrAddS) {
  // With no symmetric classes, class 13 uses ADD [.2 → inf, .08]: (.08·.5 + .02·.5)/.1 = 50.
  const MetricSummary summary = SummarizeMetrics(TwoClassExample(), {});
  EXPECT_NEAR(summary.per_class.at(13).add_or_adds_auc, 50.0, 1e-9);
  EXPECT_NEAR(summary.per_class.at(13).add_or_adds_below, 0.0, 1e-12);
  EXPECT_NEAR(summary.per_class.at(13).adds_auc, 95.0, 1e-9);
  // The YCB default list contains 13 as well.
  EXPECT_NEAR(SummarizeMetrics(TwoClassExample()).per_class.at(13).add_or_adds_auc, 95.0, 1e-9);
}

TEST(SummarizeMetrics, NanErrorThrowsNamingTheInstance) {
  std::vector<InstanceErrors> instances = TwoClassExample();
  instances[3].adds = kNaN;
  EXPECT_THAT(ThrownMessage([&] { SummarizeMetrics(instances); }), HasSubstr("instance 3"));
  EXPECT_THROW(SummarizeMetrics({}), core::Error);
}

}  // namespace
}  // namespace symfm6d::eval
