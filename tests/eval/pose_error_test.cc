#include "symfm6d/eval/pose_error.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/symmetry.h"

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace symfm6d::eval {
namespace {

using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Matrix3d Rz(double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Rigid3d Pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) { return Rigid3d(R, t); }

// TV5 points {(1,0,0), (-1,0,0), (0,2,0), (0,0,3)}.
Eigen::Matrix3Xd Tv5Points() {
  Eigen::Matrix3Xd points(3, 4);
  points << 1, -1, 0, 0,  //
      0, 0, 2, 0,         //
      0, 0, 0, 3;
  return points;
}

Eigen::Matrix3Xd RandomPoints(int n, double scale, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uniform(-scale, scale);
  Eigen::Matrix3Xd points(3, n);
  for (int i = 0; i < n; ++i) points.col(i) << uniform(rng), uniform(rng), uniform(rng);
  return points;
}

Rigid3d RandomPose(std::mt19937_64& rng, double translation_scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  q.normalize();
  std::uniform_real_distribution<double> uniform(-translation_scale, translation_scale);
  return Rigid3d(q.toRotationMatrix(), Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)));
}

// Brute-force N×N ADD-S, GT→est.
double BruteForceAddS(const Eigen::Matrix3Xd& points, const Rigid3d& est, const Rigid3d& gt) {
  const Eigen::Matrix3Xd e = est * points;
  const Eigen::Matrix3Xd g = gt * points;
  double sum = 0;
  for (Eigen::Index i = 0; i < g.cols(); ++i) {
    sum += std::sqrt((e.colwise() - g.col(i)).colwise().squaredNorm().minCoeff());
  }
  return sum / static_cast<double>(g.cols());
}

// Points on a cylinder about the object z axis: `rings` heights × `per_ring` angles.
Eigen::Matrix3Xd CylinderPoints(double radius, double height, int rings, int per_ring) {
  Eigen::Matrix3Xd points(3, rings * per_ring);
  for (int r = 0; r < rings; ++r) {
    const double z = -0.5 * height + height * r / (rings - 1);
    for (int k = 0; k < per_ring; ++k) {
      const double a = 2.0 * M_PI * (k + 0.3) / per_ring;
      points.col(r * per_ring + k) << radius * std::cos(a), radius * std::sin(a), z;
    }
  }
  return points;
}

template <typename F>
std::string ThrownMessage(F&& f) {
  try {
    f();
  } catch (const core::Error& error) {
    return error.what();
  }
  return "<no symfm6d::core::Error thrown>";
}

// ------------------------------------------------------------------------------------------------
// ADD / ADD-S

TEST(Add, Tv5RotationZ180IsTwo) {
  EXPECT_NEAR(Add(Tv5Points(), Pose(Rz(M_PI), Eigen::Vector3d::Zero()), Rigid3d()), 2.0, 1e-12);
}

TEST(AddS, Tv5RotationZ180IsSqrt5Over4) {
  const Rigid3d est = Pose(Rz(M_PI), Eigen::Vector3d::Zero());
  EXPECT_NEAR(AddS(Tv5Points(), est, Rigid3d()), std::sqrt(5.0) / 4.0, 1e-12);
  EXPECT_NEAR(AddS(Tv5Points(), est, Rigid3d()), 0.5590169944, 1e-10);
  const AddSEvaluator evaluator(Tv5Points());
  EXPECT_NEAR(evaluator.AddS(est, Rigid3d()), std::sqrt(5.0) / 4.0, 1e-12);
}

TEST(AddAndAddS, Tv5PureTranslationGivesTheShift) {
  const Rigid3d est = Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, 0, 0));
  EXPECT_NEAR(Add(Tv5Points(), est, Rigid3d()), 0.01, 1e-12);
  EXPECT_NEAR(AddS(Tv5Points(), est, Rigid3d()), 0.01, 1e-12);
}

TEST(AddAndAddS, IdenticalPosesGiveZero) {
  std::mt19937_64 rng(1);
  const Eigen::Matrix3Xd points = RandomPoints(200, 0.1, rng);
  const Rigid3d pose = RandomPose(rng, 1.0);
  EXPECT_NEAR(Add(points, pose, pose), 0.0, 1e-15);
  EXPECT_NEAR(AddS(points, pose, pose), 0.0, 1e-15);
}

TEST(AddSEvaluator, MatchesBruteForceOnRandomPointsAndPoses) {
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3Xd points = RandomPoints(300 + 150 * trial, 0.1, rng);
    const AddSEvaluator evaluator(points);
    EXPECT_EQ(evaluator.num_points(), points.cols());
    for (int p = 0; p < 20; ++p) {
      const Rigid3d gt = RandomPose(rng, 0.5);
      // Estimates from far (random) to near (a small perturbation of the GT).
      const Rigid3d est = p % 2 == 0 ? RandomPose(rng, 0.5)
                                     : gt * Rigid3d::AxisAngle(Eigen::Vector3d(1, 2, 3), 0.05 * p,
                                                               Eigen::Vector3d(0.01, 0, 0));
      const double expected = BruteForceAddS(points, est, gt);
      EXPECT_NEAR(evaluator.AddS(est, gt), expected, 1e-12) << "trial " << trial << " pose " << p;
      EXPECT_NEAR(AddS(points, est, gt), expected, 1e-12);
    }
  }
}

TEST(AddSEvaluator, RunsFromGroundTruthToEstimate) {
  // The one-sided nearest-neighbour mean is not symmetric in its arguments for a generic model:
  // AddS(est, gt) must be the GT→est direction (BOP adi, YCB toolbox knnsearch(est, gt)).
  std::mt19937_64 rng(3);
  Eigen::Matrix3Xd points(3, 101);
  points.leftCols(100) = RandomPoints(100, 0.01, rng);
  points.col(100) << 1.0, 0.0, 0.0;
  const Rigid3d gt = RandomPose(rng, 0.1);
  const Rigid3d est = gt * Rigid3d::AxisAngle(Eigen::Vector3d(0, 1, 1), 0.8);
  const double gt_to_est = BruteForceAddS(points, est, gt);
  const double est_to_gt = BruteForceAddS(points, gt, est);
  ASSERT_GT(std::abs(gt_to_est - est_to_gt), 1e-6);  // The example does distinguish them.
  const AddSEvaluator evaluator(points);
  EXPECT_NEAR(evaluator.AddS(est, gt), gt_to_est, 1e-12);
  EXPECT_NEAR(evaluator.AddS(gt, est), est_to_gt, 1e-12);
}

TEST(AddSEvaluator, SinglePointEqualsAdd) {
  Eigen::Matrix3Xd point(3, 1);
  point << 0.1, -0.2, 0.3;
  std::mt19937_64 rng(5);
  const Rigid3d est = RandomPose(rng, 1.0);
  const Rigid3d gt = RandomPose(rng, 1.0);
  EXPECT_NEAR(AddSEvaluator(point).AddS(est, gt), Add(point, est, gt), 1e-12);
}

TEST(AddSEvaluator, StillWorksAfterMove) {
  std::mt19937_64 rng(7);
  const Eigen::Matrix3Xd points = RandomPoints(500, 0.1, rng);
  const Rigid3d est = RandomPose(rng, 0.2);
  const Rigid3d gt = RandomPose(rng, 0.2);
  AddSEvaluator original(points);
  const double expected = original.AddS(est, gt);
  AddSEvaluator moved(std::move(original));
  EXPECT_DOUBLE_EQ(moved.AddS(est, gt), expected);
  AddSEvaluator assigned(RandomPoints(10, 1.0, rng));
  assigned = std::move(moved);
  EXPECT_DOUBLE_EQ(assigned.AddS(est, gt), expected);
  EXPECT_EQ(assigned.model_points(), points);
}

// ------------------------------------------------------------------------------------------------
// ADD(-S)

TEST(AddOrAddS, YcbSymmetricClassesAreTheFfb6dList) {
  EXPECT_EQ(YcbSymmetricClassIds(), (std::vector<int>{13, 16, 19, 20, 21}));
  const AddOrAddS selector;  // YCB default.
  for (int id : {13, 16, 19, 20, 21}) EXPECT_TRUE(selector.UsesAddS(id)) << id;
  for (int id : {1, 2, 12, 14, 18, 22}) EXPECT_FALSE(selector.UsesAddS(id)) << id;
}

TEST(AddOrAddS, PicksAddSForSymmetricClassesOnly) {
  const AddOrAddS selector;
  EXPECT_EQ(selector.Select(13, 0.5, 0.1), 0.1);
  EXPECT_EQ(selector.Select(2, 0.5, 0.1), 0.5);
  const AddOrAddS custom{{2}};
  EXPECT_EQ(custom.Select(2, 0.5, 0.1), 0.1);
  EXPECT_EQ(custom.Select(13, 0.5, 0.1), 0.5);

  const Rigid3d est = Pose(Rz(M_PI), Eigen::Vector3d::Zero());
  EXPECT_NEAR(selector.Compute(13, Tv5Points(), est, Rigid3d()), std::sqrt(5.0) / 4.0, 1e-12);
  EXPECT_NEAR(selector.Compute(2, Tv5Points(), est, Rigid3d()), 2.0, 1e-12);
  const AddSEvaluator evaluator(Tv5Points());
  EXPECT_NEAR(selector.Compute(13, evaluator, est, Rigid3d()), std::sqrt(5.0) / 4.0, 1e-12);
  EXPECT_NEAR(selector.Compute(2, evaluator, est, Rigid3d()), 2.0, 1e-12);
}

// ------------------------------------------------------------------------------------------------
// BOP errors

TEST(Re, Tv6RotationErrorsInDegrees) {
  EXPECT_NEAR(Re(Rz(M_PI / 2), Eigen::Matrix3d::Identity()), 90.0, 1e-9);
  EXPECT_NEAR(Re(Rz(M_PI), Eigen::Matrix3d::Identity()), 180.0, 1e-6);
  EXPECT_NEAR(Re(Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()), 0.0, 1e-6);
  // re depends only on R_e R_gᵀ.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
  EXPECT_NEAR(Re(Rz(0.3) * R, R), 0.3 * 180.0 / M_PI, 1e-9);
}

TEST(Te, Tv6TranslationError) {
  EXPECT_NEAR(Te(Eigen::Vector3d(3, 4, 0), Eigen::Vector3d::Zero()), 5.0, 1e-12);
  EXPECT_NEAR(Te(Eigen::Vector3d::Zero(), Eigen::Vector3d(3, 4, 0)), 5.0, 1e-12);
}

TEST(Mssd, IdentityOnlyIsTheMaximumPointDistance) {
  const Rigid3d est = Pose(Rz(M_PI), Eigen::Vector3d::Zero());
  // Distances under Rz180: 2, 2, 4, 0.
  EXPECT_NEAR(Mssd(Tv5Points(), est, Rigid3d(), {Rigid3d()}), 4.0, 1e-12);
  // With the estimate's own rotation among the symmetries the error vanishes.
  EXPECT_NEAR(Mssd(Tv5Points(), est, Rigid3d(), {Rigid3d(), est}), 0.0, 1e-12);
}

TEST(Mssd, AppliesTheSymmetryToTheGroundTruthWithItsOffset) {
  // A point set symmetric under a 180° turn about the z line through o = (0.1, 0, 0).
  std::mt19937_64 rng(11);
  const Rigid3d sym =
      Rigid3d::AxisAngle(Eigen::Vector3d::UnitZ(), M_PI, Eigen::Vector3d(0.1, 0, 0));
  const Eigen::Matrix3Xd half = RandomPoints(50, 0.1, rng);
  Eigen::Matrix3Xd points(3, 100);
  points << half, sym * half;
  const Rigid3d gt = RandomPose(rng, 1.0);
  const Rigid3d est = gt * sym;  // Equivalent to gt for this object.
  EXPECT_NEAR(Mssd(points, est, gt, {Rigid3d(), sym}), 0.0, 1e-12);
  // Without the symmetry: max_i ‖R_g (S p_i − p_i)‖ = max_i ‖S p_i − p_i‖.
  const double expected = (sym * points - points).colwise().norm().maxCoeff();
  EXPECT_NEAR(Mssd(points, est, gt, {Rigid3d()}), expected, 1e-12);
  EXPECT_GT(expected, 0.05);
}

TEST(Mssd, ContinuousZSymmetryOfACylinderForgivesRotationsAboutTheAxis) {
  const double radius = 0.05;
  const Eigen::Matrix3Xd points = CylinderPoints(radius, 0.1, 5, 36);
  geometry::ObjectSymmetry symmetry;
  symmetry.continuous.push_back(geometry::ContinuousSymmetry{});  // z through the origin.
  const std::vector<Rigid3d> syms = geometry::SymmetryTransformsBop(symmetry, 0.01);
  ASSERT_EQ(syms.size(), 315u);
  const Rigid3d gt(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, -2, 0.5).normalized()).matrix(),
                   Eigen::Vector3d(0.05, -0.02, 0.8));
  // The discretisation step is 2π/315; the nearest transform is within half of it, which moves a
  // point at `radius` by at most radius·π/315.
  const double bound = radius * M_PI / 315.0 + 1e-12;
  for (double degrees : {0.0, 37.0, 90.0, 200.0, 359.0}) {
    const Rigid3d est = gt * Rigid3d::AxisAngle(Eigen::Vector3d::UnitZ(), degrees * M_PI / 180.0);
    EXPECT_LE(Mssd(points, est, gt, syms), bound) << degrees << " deg";
  }
  const Rigid3d est37 = gt * Rigid3d::AxisAngle(Eigen::Vector3d::UnitZ(), 37.0 * M_PI / 180.0);
  EXPECT_NEAR(Add(points, est37, gt), 2 * radius * std::sin(18.5 * M_PI / 180.0), 1e-12);
  EXPECT_GT(Add(points, est37, gt), 0.03);
  // A rotation about a different axis is not forgiven.
  const Rigid3d tilted = gt * Rigid3d::AxisAngle(Eigen::Vector3d::UnitX(), 0.5);
  EXPECT_GT(Mssd(points, tilted, gt, syms), 0.02);
}

TEST(Mspd, SinglePointShiftProjectsToPixels) {
  PinholeCamera camera{500, 500, 320, 240, 640, 480};
  Eigen::Matrix3Xd origin = Eigen::Matrix3Xd::Zero(3, 1);
  const Rigid3d gt(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1));
  const Rigid3d est(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, -0.02, 1));
  EXPECT_NEAR(Mspd(origin, camera, est, gt, {Rigid3d()}), std::hypot(5.0, 10.0), 1e-9);
  // Depth only: the origin still projects to the principal point.
  const Rigid3d far(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 2));
  EXPECT_NEAR(Mspd(origin, camera, far, gt, {Rigid3d()}), 0.0, 1e-12);
}

TEST(Mspd, ContinuousZSymmetryOfACylinderForgivesRotationsAboutTheAxis) {
  const PinholeCamera camera{500, 500, 320, 240, 640, 480};
  const Eigen::Matrix3Xd points = CylinderPoints(0.05, 0.1, 5, 36);
  geometry::ObjectSymmetry symmetry;
  symmetry.continuous.push_back(geometry::ContinuousSymmetry{});
  const std::vector<Rigid3d> syms = geometry::SymmetryTransformsBop(symmetry, 0.01);
  const Rigid3d gt(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).matrix(),
                   Eigen::Vector3d(0.02, 0.01, 1.0));
  const Rigid3d est = gt * Rigid3d::AxisAngle(Eigen::Vector3d::UnitZ(), 37.0 * M_PI / 180.0);
  // 3-D discretisation error <= 0.05·π/315 ≈ 5e-4 m at depth >= 0.9 m: well under 0.5 px.
  EXPECT_LT(Mspd(points, camera, est, gt, syms), 0.5);
  EXPECT_GT(Mspd(points, camera, est, gt, {Rigid3d()}), 10.0);
  EXPECT_NEAR(Mspd(points, camera, gt, gt, syms), 0.0, 1e-12);
}

// ------------------------------------------------------------------------------------------------
// Bad input

TEST(PoseErrorInput, NanPoseTranslationThrows) {
  const Rigid3d bad = Rigid3d::Unchecked(Eigen::Matrix3d::Identity(), Eigen::Vector3d(kNaN, 0, 0));
  const Eigen::Matrix3Xd points = Tv5Points();
  EXPECT_THAT(ThrownMessage([&] { Add(points, bad, Rigid3d()); }), HasSubstr("est translation"));
  EXPECT_THAT(ThrownMessage([&] { AddS(points, Rigid3d(), bad); }), HasSubstr("gt translation"));
  const AddSEvaluator evaluator(points);
  EXPECT_THAT(ThrownMessage([&] { evaluator.AddS(bad, Rigid3d()); }), HasSubstr("est translation"));
  EXPECT_THROW(Mssd(points, bad, Rigid3d(), {Rigid3d()}), core::Error);
  EXPECT_THROW(
      Mspd(points, PinholeCamera{500, 500, 320, 240, 640, 480}, Rigid3d(), bad, {Rigid3d()}),
      core::Error);
  EXPECT_THROW(Te(Eigen::Vector3d(kNaN, 0, 0), Eigen::Vector3d::Zero()), core::Error);
  EXPECT_THROW(Re(Eigen::Matrix3d::Constant(kNaN), Eigen::Matrix3d::Identity()), core::Error);
}

TEST(PoseErrorInput, EmptyPointsThrow) {
  const Eigen::Matrix3Xd empty(3, 0);
  EXPECT_THAT(ThrownMessage([&] { Add(empty, Rigid3d(), Rigid3d()); }), HasSubstr("empty"));
  EXPECT_THAT(ThrownMessage([&] { AddSEvaluator evaluator(empty); }), HasSubstr("empty"));
  EXPECT_THAT(ThrownMessage([&] { AddS(empty, Rigid3d(), Rigid3d()); }), HasSubstr("empty"));
  EXPECT_THROW(Mssd(empty, Rigid3d(), Rigid3d(), {Rigid3d()}), core::Error);
  EXPECT_THROW(
      Mspd(empty, PinholeCamera{500, 500, 320, 240, 640, 480}, Rigid3d(), Rigid3d(), {Rigid3d()}),
      core::Error);
}

TEST(PoseErrorInput, NonFinitePointsThrow) {
  Eigen::Matrix3Xd points = Tv5Points();
  points(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THAT(ThrownMessage([&] { Add(points, Rigid3d(), Rigid3d()); }), HasSubstr("NaN or Inf"));
  EXPECT_THROW(AddSEvaluator{points}, core::Error);
  EXPECT_THROW(Mssd(points, Rigid3d(), Rigid3d(), {Rigid3d()}), core::Error);
}

TEST(PoseErrorInput, EmptySymmetriesAndBadCameraThrow) {
  const Eigen::Matrix3Xd points = Tv5Points();
  EXPECT_THAT(ThrownMessage([&] { Mssd(points, Rigid3d(), Rigid3d(), {}); }),
              HasSubstr("sym_transforms is empty"));
  const Rigid3d gt(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 10));
  EXPECT_THROW(Mspd(points, PinholeCamera{500, 500, 320, 240, 640, 480}, gt, gt, {}), core::Error);
  EXPECT_THROW(Mspd(points, PinholeCamera{0, 500, 320, 240, 640, 480}, gt, gt, {Rigid3d()}),
               core::Error);
  // A model point in the camera plane z = 0 has no projection.
  EXPECT_THAT(ThrownMessage([&] {
                Mspd(points, PinholeCamera{500, 500, 320, 240, 640, 480}, Rigid3d(), Rigid3d(),
                     {Rigid3d()});
              }),
              HasSubstr("z = 0"));
}

}  // namespace
}  // namespace symfm6d::eval
