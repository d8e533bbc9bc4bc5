#include "symfm6d/engine/pose_estimation.h"

#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/tensor/tensor.h"

#include <gtest/gtest.h>

namespace symfm6d::engine {
namespace {

struct Scene {
  models::ModelOutput output;
  torch::Tensor points;  // [N, 3]
};

// Network outputs made from simulated votes: object o's points are segmented as class_ids[o].
Scene MakeScene(const std::vector<int>& class_ids,
                const std::vector<geometry::Rigid3d>& poses,
                const Eigen::Matrix3Xd& kps,
                int points_per_object,
                float noise) {
  const Eigen::Matrix3Xd surface = geometry::SampleBoxSurface({0.08, 0.06, 0.1}, 3000, 1);
  geometry::VoteSimulation sim;
  sim.noise_sigma = noise;
  sim.outlier_fraction = 0.05;
  const int64_t n = static_cast<int64_t>(class_ids.size()) * points_per_object;
  Scene scene;
  scene.output.seg_logits = torch::zeros({1, 22, n});
  scene.output.kp_offsets = torch::zeros({1, kps.cols(), n, 3});
  scene.output.ctr_offsets = torch::zeros({1, 1, n, 3});
  scene.points = torch::zeros({n, 3});
  for (size_t o = 0; o < class_ids.size(); ++o) {
    const geometry::ObjectVotes v = geometry::SimulateVotes(
        surface, poses[o], kps, Eigen::Vector3d::Zero(), points_per_object, sim, 10 + o);
    const int64_t start = static_cast<int64_t>(o) * points_per_object;
    const auto rows = torch::indexing::Slice(start, start + points_per_object);
    scene.points.index_put_({rows}, tensor::PointsToTensor(v.points));
    scene.output.ctr_offsets[0][0].index_put_({rows}, tensor::PointsToTensor(v.centre_offsets));
    for (Eigen::Index j = 0; j < kps.cols(); ++j) {
      scene.output.kp_offsets[0][j].index_put_({rows},
                                               tensor::PointsToTensor(v.keypoint_offsets[j]));
    }
    scene.output.seg_logits[0][class_ids[o]].index_put_({rows}, 10.0);
  }
  return scene;
}

Eigen::Matrix3Xd Keypoints() {
  return geometry::FarthestPointSample(geometry::SampleBoxSurface({0.08, 0.06, 0.1}, 2000, 2), 8);
}

geometry::Rigid3d Pose(double angle, const Eigen::Vector3d& t) {
  return geometry::Rigid3d(
      Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix(), t);
}

TEST(EstimatePoses, OnePosePerClassFromTheVotes) {
  const Eigen::Matrix3Xd kps = Keypoints();
  const std::vector<geometry::Rigid3d> poses = {Pose(0.3, {0.1, 0, 0.8}),
                                                Pose(-1.0, {-0.15, 0.05, 0.9})};
  const Scene scene = MakeScene({3, 7}, poses, kps, 1500, 0.005f);
  std::map<int, ClassModel> classes;
  for (int c : {3, 7}) classes[c] = ClassModel{kps, Eigen::Vector3d::Zero(), 0.08, {}};
  const std::vector<PoseEstimate> estimates = EstimatePoses(scene.output, 0, scene.points, classes);
  ASSERT_EQ(estimates.size(), 2u);
  for (size_t o = 0; o < 2; ++o) {
    EXPECT_EQ(estimates[o].class_id, o == 0 ? 3 : 7);
    EXPECT_LT((estimates[o].cam0_from_obj.translation() - poses[o].translation()).norm(), 3e-3);
    EXPECT_LT(
        geometry::RotationAngleDegrees(estimates[o].cam0_from_obj.rotation(), poses[o].rotation()),
        3.0);
  }
}

TEST(EstimatePoses, MultiInstanceSeparatesTwoObjectsOfOneClass) {
  const Eigen::Matrix3Xd kps = Keypoints();
  const std::vector<geometry::Rigid3d> poses = {Pose(0.3, {0.1, 0, 0.8}),
                                                Pose(1.2, {-0.12, 0.02, 0.85})};
  const Scene scene = MakeScene({5, 5}, poses, kps, 1200, 0.005f);
  std::map<int, ClassModel> classes = {{5, ClassModel{kps, Eigen::Vector3d::Zero(), 0.08, {}}}};
  PoseEstimationOptions options;
  EXPECT_EQ(EstimatePoses(scene.output, 0, scene.points, classes, options).size(),
            1u);  // The reference.
  options.multi_instance = true;
  const std::vector<PoseEstimate> estimates =
      EstimatePoses(scene.output, 0, scene.points, classes, options);
  ASSERT_EQ(estimates.size(), 2u);
  for (const geometry::Rigid3d& truth : poses) {
    double best = 1e9;
    for (const PoseEstimate& e : estimates)
      best = std::min(best, (e.cam0_from_obj.translation() - truth.translation()).norm());
    EXPECT_LT(best, 3e-3);
  }
}

// Two instances of one class: the votes of the second scatter (its keypoint offsets are noise),
// so its pose is wrong; the score ranks the correct one first. Weaker segmentation lowers it too.
TEST(EstimatePoses, TheCorrectEstimateScoresAboveAWrongOne) {
  const Eigen::Matrix3Xd kps = Keypoints();
  const std::vector<geometry::Rigid3d> poses = {Pose(0.3, {0.1, 0, 0.8}),
                                                Pose(1.2, {-0.12, 0.02, 0.85})};
  Scene scene = MakeScene({5, 5}, poses, kps, 1200, 0.005f);
  const auto second = torch::indexing::Slice(1200, 2400);
  torch::manual_seed(4);
  for (int64_t j = 0; j < kps.cols(); ++j) {
    scene.output.kp_offsets[0][j].index_put_({second}, torch::rand({1200, 3}) * 0.3 - 0.15);
  }
  std::map<int, ClassModel> classes = {{5, ClassModel{kps, Eigen::Vector3d::Zero(), 0.08, {}}}};
  PoseEstimationOptions options;
  options.multi_instance = true;
  auto estimate_near = [&](const std::vector<PoseEstimate>& estimates, int o) {
    const PoseEstimate* best = nullptr;
    for (const PoseEstimate& e : estimates) {
      const double d = (e.cam0_from_obj.translation() - poses[o].translation()).norm();
      if (best == nullptr ||
          d < (best->cam0_from_obj.translation() - poses[o].translation()).norm())
        best = &e;
    }
    return best;
  };
  const std::vector<PoseEstimate> estimates =
      EstimatePoses(scene.output, 0, scene.points, classes, options);
  ASSERT_EQ(estimates.size(), 2u);
  const PoseEstimate* correct = estimate_near(estimates, 0);
  const PoseEstimate* wrong = estimate_near(estimates, 1);
  ASSERT_NE(correct, wrong);
  EXPECT_LT(geometry::RotationAngleDegrees(correct->cam0_from_obj.rotation(), poses[0].rotation()),
            3.0);
  EXPECT_GT(geometry::RotationAngleDegrees(wrong->cam0_from_obj.rotation(), poses[1].rotation()),
            10.0);
  EXPECT_GT(correct->score, 0.3);
  EXPECT_LE(correct->score, 0.5 + 1e-9);  // Half of the class's points are its own.
  EXPECT_LT(wrong->score, 0.6 * correct->score);

  // The same votes with a less certain segmentation of the first object score lower.
  const double before = correct->score;
  scene.output.seg_logits[0][5].index_put_({torch::indexing::Slice(0, 1200)}, 1.0);
  const std::vector<PoseEstimate> unsure =
      EstimatePoses(scene.output, 0, scene.points, classes, options);
  ASSERT_EQ(unsure.size(), 2u);
  EXPECT_LT(estimate_near(unsure, 0)->score, 0.5 * before);
}

TEST(EstimatePoses, NoObjectsGiveAnEmptyResult) {
  const Eigen::Matrix3Xd kps = Keypoints();
  Scene scene = MakeScene({3}, {Pose(0.3, {0.1, 0, 0.8})}, kps, 500, 0.005f);
  scene.output.seg_logits.zero_();
  scene.output.seg_logits[0][0].fill_(5.0);  // Everything background.
  std::map<int, ClassModel> classes = {{3, ClassModel{kps, Eigen::Vector3d::Zero(), 0.08, {}}}};
  EXPECT_TRUE(EstimatePoses(scene.output, 0, scene.points, classes).empty());
  EXPECT_THROW(EstimatePoses(scene.output, 1, scene.points, classes), core::Error);
}

}  // namespace
}  // namespace symfm6d::engine
