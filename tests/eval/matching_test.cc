#include "symfm6d/eval/matching.h"

#include "symfm6d/core/check.h"
#include "symfm6d/eval/auc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace symfm6d::eval {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Rigid3d At(double x, double y) { return Rigid3d(Eigen::Matrix3d::Identity(), {x, y, 1.0}); }

// A one-point model at the origin: ADD = ADD-S = the distance between the translations, so every
// error below is known by hand.
struct OneImage {
  AddSEvaluator point{Eigen::Matrix3Xd::Zero(3, 1)};
  std::map<int, const AddSEvaluator*> evaluators{{1, &point}, {2, &point}};
  // Two instances of class 1, one of class 2.
  std::vector<GroundTruthInstance> gts{{1, At(0, 0)}, {1, At(0.5, 0)}, {2, At(0, 0.5)}};
  // Several estimates per object, of differing score and error.
  std::vector<PoseCandidate> candidates{
      {1, At(0.01, 0), 0.9},   // 0: instance 0, 1 cm, best score
      {1, At(0.002, 0), 0.2},  // 1: instance 0, 2 mm
      {1, At(0.55, 0), 0.5},   // 2: instance 1, 5 cm
      {1, At(0.501, 0), 0.1},  // 3: instance 1, 1 mm, lowest score
      {2, At(0, 0.53), 0.3},   // 4: class 2, 3 cm
      {2, At(0, 0.5), 0.1},    // 5: class 2, exact
      {7, At(0, 0), 1.0},      // 6: a class without ground truth (a false positive)
  };
  std::vector<double> Errors(Matching matching, std::vector<int>* indices = nullptr) const {
    std::vector<double> errors;
    for (const InstanceMatch& m : MatchImage(gts, candidates, evaluators, matching)) {
      EXPECT_EQ(m.add, m.adds);  // One point: ADD and ADD-S agree.
      errors.push_back(m.adds);
      if (indices != nullptr) indices->push_back(m.index);
    }
    return errors;
  }
};

void ExpectErrors(const std::vector<double>& actual, const std::vector<double>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (size_t i = 0; i < actual.size(); ++i) {
    if (std::isinf(expected[i])) {
      EXPECT_TRUE(std::isinf(actual[i])) << i;
    } else {
      EXPECT_NEAR(actual[i], expected[i], 1e-12) << i;
    }
  }
}

// The VOCap AUC over 10 cm by hand: sorted errors e_1..e_m (the rest missed) out of n give
// Σ_k (e_k − e_{k−1})·k/n + (0.1 − e_m)·m/n, over 0.1, in percent.
TEST(MatchImage, BopTakesTheBestScoredPerObjectOptimisticTheLowestError) {
  const OneImage image;
  std::vector<int> bop_indices, ycbv_indices, optimistic_indices;
  // bop: class 1 keeps its 2 best-scored (0 and 2), class 2 its best (4).
  const std::vector<double> bop = image.Errors(Matching::kBop, &bop_indices);
  ExpectErrors(bop, {0.01, 0.05, 0.03});
  EXPECT_EQ(bop_indices, (std::vector<int>{0, 2, 4}));
  // (0.01·1/3 + 0.02·2/3 + 0.02·1 + 0.05·1) / 0.1
  EXPECT_NEAR(YcbAuc(bop), 100 * (0.01 / 3 + 0.02 * 2 / 3 + 0.02 + 0.05) / 0.1, 1e-9);
  // ycbv: one estimate per class (0 and 4); the second instance of class 1 is missed.
  const std::vector<double> ycbv = image.Errors(Matching::kYcbVideo, &ycbv_indices);
  ExpectErrors(ycbv, {0.01, kInf, 0.03});
  EXPECT_EQ(ycbv_indices, (std::vector<int>{0, -1, 4}));
  EXPECT_NEAR(YcbAuc(ycbv), 100 * (0.01 / 3 + 0.02 * 2 / 3 + 0.07 * 2 / 3) / 0.1, 1e-9);
  // optimistic: the lowest error whatever the score (1, 3, 5).
  const std::vector<double> optimistic =
      image.Errors(Matching::kOptimisticLowestError, &optimistic_indices);
  ExpectErrors(optimistic, {0.002, 0.001, 0.0});
  EXPECT_EQ(optimistic_indices, (std::vector<int>{1, 3, 5}));
  EXPECT_NEAR(YcbAuc(optimistic), 100 * (0.001 * 2 / 3 + 0.001 + 0.098) / 0.1, 1e-9);
  EXPECT_GT(YcbAuc(optimistic), YcbAuc(bop));
}

TEST(MatchImage, InScoreOrderEachEstimateTakesTheNearestFreeInstance) {
  OneImage image;
  // Class 1's best-scored estimate lies nearer instance 1; the second-best then takes instance 0
  // although it is nearer instance 1 as well.
  image.candidates = {{1, At(0.49, 0), 0.9}, {1, At(0.4, 0), 0.8}, {1, At(0.0, 0), 0.1}};
  std::vector<int> indices;
  ExpectErrors(image.Errors(Matching::kBop, &indices), {0.4, 0.01, kInf});
  EXPECT_EQ(indices, (std::vector<int>{1, 0, -1}));
  // Every estimate is used at most once, also by the optimistic matching.
  image.candidates = {{1, At(0.0, 0), 0.5}};
  indices.clear();
  ExpectErrors(image.Errors(Matching::kOptimisticLowestError, &indices), {0.0, kInf, kInf});
  EXPECT_EQ(indices, (std::vector<int>{0, -1, -1}));
  // No estimate at all: every instance missed.
  image.candidates.clear();
  ExpectErrors(image.Errors(Matching::kBop), {kInf, kInf, kInf});
}

TEST(MatchImage, BadInputNamesTheProblem) {
  OneImage image;
  image.candidates[2].score = std::nan("");
  EXPECT_THROW(image.Errors(Matching::kBop), core::Error);
  OneImage unknown;
  unknown.gts.push_back({9, At(0, 0)});
  try {
    unknown.Errors(Matching::kBop);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("class 9, which has no model points"), std::string::npos)
        << e.what();
  }
}

TEST(ParseMatching, ReadsTheNamesItWrites) {
  for (Matching m : {Matching::kBop, Matching::kYcbVideo, Matching::kOptimisticLowestError}) {
    EXPECT_EQ(ParseMatching(MatchingName(m), "eval.matching"), m);
  }
  try {
    ParseMatching("lowest", "--matching");
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--matching: unknown matching 'lowest' (choose bop"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace symfm6d::eval
