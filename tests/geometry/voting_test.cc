#include "symfm6d/geometry/voting.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/synthetic.h"

#include <gtest/gtest.h>

#include <random>

namespace symfm6d::geometry {
namespace {

TEST(VotePose, RecoversThePoseFromNoisyVotes) {
  const Rigid3d cam_from_obj(
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
      Eigen::Vector3d(0.05, -0.1, 0.8));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.06, 0.06);
  Eigen::Matrix3Xd kps(3, 8);
  for (int i = 0; i < kps.size(); ++i) kps.data()[i] = u(rng);
  const Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  const Eigen::Matrix3Xd surface = SampleBoxSurface(Eigen::Vector3d(0.1, 0.08, 0.12), 3000, 1);
  const ObjectVotes votes =
      SimulateVotes(surface, cam_from_obj, kps, centre, 2000, VoteSimulation(), 3);
  const VotingResult result = VotePose(votes, kps, centre);
  EXPECT_LT((result.cam_from_obj.translation() - cam_from_obj.translation()).norm(), 2e-3);
  EXPECT_LT(RotationAngleDegrees(result.cam_from_obj.rotation(), cam_from_obj.rotation()), 2.0);
  EXPECT_EQ(result.keypoints_in_cam.size(), 8u);
  // Outliers (about 10 %) are mostly outside the centre mode.
  EXPECT_GT(result.inliers.size(), 1600u);
  EXPECT_LT(result.inliers.size(), 1990u);
}

TEST(VotePose, InconsistentInputsAreErrors) {
  ObjectVotes votes;
  votes.points = Eigen::Matrix3Xf::Zero(3, 10);
  votes.centre_offsets = Eigen::Matrix3Xf::Zero(3, 9);
  EXPECT_THROW(VotePose(votes, Eigen::Matrix3Xd(3, 0), Eigen::Vector3d::Zero()), core::Error);
  EXPECT_THROW(VotePose(ObjectVotes(), Eigen::Matrix3Xd(3, 0), Eigen::Vector3d::Zero()),
               core::Error);
}

}  // namespace
}  // namespace symfm6d::geometry
