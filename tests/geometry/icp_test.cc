#include "symfm6d/geometry/icp.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/synthetic.h"

#include <gtest/gtest.h>

#include <random>

namespace symfm6d::geometry {
namespace {

Rigid3d Pose(const Eigen::Vector3d& axis, double angle_rad, const Eigen::Vector3d& t) {
  return Rigid3d(Rigid3d::AxisAngle(axis, angle_rad).rotation(), t);
}

// The camera-facing half of a box's surface samples, posed by cam_from_obj, with noise.
Eigen::Matrix3Xd VisibleSide(const Eigen::Matrix3Xd& model,
                             const Rigid3d& cam_from_obj,
                             double noise_m,
                             uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  const Eigen::Vector3d towards_camera = cam_from_obj.Inverse().translation().normalized();
  std::vector<Eigen::Vector3d> kept;
  for (Eigen::Index i = 0; i < model.cols(); ++i) {
    if (model.col(i).dot(towards_camera) > 0) {
      kept.push_back(cam_from_obj * Eigen::Vector3d(model.col(i)) +
                     Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
  }
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(kept.size()));
  for (size_t i = 0; i < kept.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = kept[i];
  return out;
}

TEST(RefinePoseIcp, RecoversAPerturbedPoseFromTheVisibleSide) {
  const Eigen::Matrix3Xd model = SampleBoxSurface({0.12, 0.08, 0.05}, 3000, 1);
  const Rigid3d truth =
      Pose(Eigen::Vector3d(0.3, -0.5, 0.8), 0.9, Eigen::Vector3d(0.05, -0.02, 0.7));
  const Eigen::Matrix3Xd observed =
      VisibleSide(SampleBoxSurface({0.12, 0.08, 0.05}, 2000, 2), truth, 0.001, 3);
  // 4° about the object's centre and 1.1 cm off.
  const Rigid3d start = truth * Pose(Eigen::Vector3d(1, 1, 0), 4.0 * M_PI / 180,
                                     Eigen::Vector3d(0.008, -0.006, 0.005));
  IcpOptions options;
  options.max_iterations = 50;
  const IcpResult result = RefinePoseIcp(start, model, observed, options);
  EXPECT_GT(result.iterations, 1);
  EXPECT_LT((result.cam_from_obj.translation() - truth.translation()).norm(), 0.002);
  EXPECT_LT(RotationAngleDegrees(result.cam_from_obj.rotation(), truth.rotation()), 1.0);
  EXPECT_LT(result.rms_m, 0.003);
  // It improves on the start by a wide margin.
  EXPECT_GT((start.translation() - truth.translation()).norm(),
            5 * (result.cam_from_obj.translation() - truth.translation()).norm());
}

TEST(RefinePoseIcp, OutliersFartherThanTheGateAreIgnored) {
  const Eigen::Matrix3Xd model = SampleCylinderSurface(0.04, 0.1, 3000, 4);
  const Rigid3d truth = Pose(Eigen::Vector3d(1, 0, 0), 1.2, Eigen::Vector3d(0, 0.03, 0.6));
  Eigen::Matrix3Xd observed = VisibleSide(model, truth, 0.0005, 5);
  // A tenth of the points is clutter 5 cm behind the object.
  for (Eigen::Index i = 0; i < observed.cols(); i += 10) observed(2, i) += 0.05;
  const Rigid3d start = Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.005, 0, 0)) * truth;
  const IcpResult result = RefinePoseIcp(start, model, observed);
  EXPECT_LT((result.cam_from_obj.translation() - truth.translation()).norm(), 0.002);
}

TEST(RefinePoseIcp, TooFewPointsKeepThePose) {
  const Eigen::Matrix3Xd model = SampleBoxSurface({0.1, 0.1, 0.1}, 500, 6);
  const Rigid3d start(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.5));
  const Eigen::Matrix3Xd few = Eigen::Matrix3Xd::Constant(3, 4, 0.5);
  const IcpResult result = RefinePoseIcp(start, model, few);
  EXPECT_EQ(result.iterations, 0);
  EXPECT_TRUE(result.cam_from_obj.translation().isApprox(start.translation()));
  // Points beyond the gate: no correspondence, no change.
  const Eigen::Matrix3Xd far = Eigen::Matrix3Xd::Constant(3, 100, 5.0);
  EXPECT_EQ(RefinePoseIcp(start, model, far).iterations, 0);
  IcpOptions bad;
  bad.trim_fraction = 1.0;
  EXPECT_THROW(RefinePoseIcp(start, model, few, bad), core::Error);
}

}  // namespace
}  // namespace symfm6d::geometry
