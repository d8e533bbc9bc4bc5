#include "symfm6d/preprocess/sample_builder.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

namespace symfm6d::preprocess {
namespace {

// A camera `height` metres above the world plane z = 0, looking straight down, turned by `yaw`.
ViewInput TopDownView(const Eigen::Vector2d& xy, double height, double yaw, uint8_t shade) {
  ViewInput view;
  view.camera = {90.0, 90.0, 39.5, 29.5, 80, 60};
  const Eigen::Matrix3d down = Eigen::Vector3d(1, -1, -1).asDiagonal();
  view.world_from_cam =
      geometry::Rigid3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * down,
                        Eigen::Vector3d(xy.x(), xy.y(), height));
  view.depth = cv::Mat(60, 80, CV_32F, cv::Scalar(static_cast<float>(height)));
  view.rgb = cv::Mat(60, 80, CV_8UC3, cv::Scalar(shade, 2 * shade, 3 * shade));
  view.object_index = cv::Mat(60, 80, CV_32S, cv::Scalar(-1));
  view.object_index(cv::Rect(30, 20, 20, 20)).setTo(0);
  return view;
}

SampleOptions SmallOptions() {
  SampleOptions options;
  options.sampling.points_per_view = 1024;
  return options;
}

ObjectTarget Object() {
  ObjectTarget object;
  object.class_id = 5;
  object.cam0_from_obj = geometry::Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.7));
  object.keypoints_in_obj = 0.03 * Eigen::Matrix3Xd::Identity(3, 8);
  return object;
}

TEST(BuildSample, FusesViewsIntoView0sFrame) {
  std::vector<ViewInput> views = {TopDownView({0, 0}, 0.7, 0.0, 10),
                                  TopDownView({0.1, -0.05}, 0.8, 0.6, 20)};
  views[1].depth(cv::Rect(5, 5, 10, 10)).setTo(0.f);  // A hole, filled by ip_basic.
  std::mt19937_64 rng(1);
  const std::optional<Sample> sample = BuildSample(views, {Object()}, SmallOptions(), rng);
  ASSERT_TRUE(sample.has_value());
  ASSERT_EQ(sample->points.cols(), 2048);
  ASSERT_EQ(sample->features.rows(), 9);
  ASSERT_EQ(sample->choose.size(), 2u);
  // Every fused point lies on the world plane z = 0.
  const geometry::Rigid3d& world_from_cam0 = views[0].world_from_cam;
  for (Eigen::Index i = 0; i < sample->points.cols(); ++i) {
    const Eigen::Vector3d world =
        world_from_cam0 * Eigen::Vector3d(sample->points.col(i).cast<double>());
    ASSERT_NEAR(world.z(), 0.0, 1e-5) << "point " << i;
  }
  // Features: xyz | rgb | normal. The plane faces camera 0: normal (0, 0, -1) in view 0's frame.
  EXPECT_TRUE(sample->features.topRows(3).isApprox(sample->points));
  EXPECT_FLOAT_EQ(sample->features(3, 0), 10.f);
  EXPECT_FLOAT_EQ(sample->features(5, 1500), 60.f);
  int checked = 0;
  for (Eigen::Index i = 0; i < sample->points.cols(); ++i) {
    if (sample->features.col(i).tail<3>().norm() < 0.5f) continue;  // Border pixels: no normal.
    EXPECT_NEAR(sample->features(8, i), -1.f, 1e-4);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  // Pyramid and fusion sizes for 2 views of 1024 points.
  EXPECT_EQ(sample->pyramid.xyz[3].cols(), 32);
  EXPECT_EQ(sample->fusion.encoder[0].r2p[1].size(), 256u * 16u);
  EXPECT_EQ(sample->fusion.encoder[0].p2r[0].size(), 20u * 15u);
}

TEST(BuildSample, TargetsComeFromView0sGroundTruth) {
  const std::vector<ViewInput> views = {TopDownView({0, 0}, 0.7, 0.0, 10)};
  std::mt19937_64 rng(2);
  const std::optional<Sample> sample = BuildSample(views, {Object()}, SmallOptions(), rng);
  ASSERT_TRUE(sample.has_value());
  int on_object = 0;
  for (int i = 0; i < 1024; ++i) {
    const int32_t p = sample->choose[0][i];
    const bool inside = (p % 80) >= 30 && (p % 80) < 50 && (p / 80) >= 20 && (p / 80) < 40;
    EXPECT_EQ(sample->targets.labels[i], inside ? 5 : 0);
    if (!inside) continue;
    ++on_object;
    const Eigen::Vector3f kp0 =
        sample->points.col(i) - sample->targets.kp_offsets.block<1, 3>(i, 0).transpose();
    EXPECT_LT((kp0 - Eigen::Vector3f(0.03f, 0, 0.7f)).norm(), 1e-6);
  }
  EXPECT_GT(on_object, 50);
}

TEST(BuildSample, TooFewValidPixelsAndBadViews) {
  std::vector<ViewInput> views = {TopDownView({0, 0}, 0.7, 0.0, 10)};
  views[0].depth.setTo(0.f);
  views[0].depth(cv::Rect(0, 0, 10, 10)).setTo(0.7f);  // 100 valid pixels < 400.
  SampleOptions options = SmallOptions();
  options.fill_depth = false;
  std::mt19937_64 rng(3);
  EXPECT_FALSE(BuildSample(views, {}, options, rng).has_value());
  std::vector<ViewInput> mismatched = {TopDownView({0, 0}, 0.7, 0.0, 10),
                                       TopDownView({0, 0}, 0.7, 0.0, 10)};
  mismatched[1].rgb = cv::Mat(30, 40, CV_8UC3);
  try {
    BuildSample(mismatched, {}, SmallOptions(), rng);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("view 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace symfm6d::preprocess
