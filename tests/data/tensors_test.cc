#include "symfm6d/data/tensors.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

namespace symfm6d::data {
namespace {

preprocess::ViewInput TopDownView(const Eigen::Vector2d& xy,
                                  double height,
                                  double yaw,
                                  uint8_t shade) {
  preprocess::ViewInput view;
  view.camera = {70.0, 70.0, 31.5, 23.5, 64, 48};
  const Eigen::Matrix3d down = Eigen::Vector3d(1, -1, -1).asDiagonal();
  view.world_from_cam =
      geometry::Rigid3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * down,
                        Eigen::Vector3d(xy.x(), xy.y(), height));
  view.depth = cv::Mat(48, 64, CV_32F, cv::Scalar(static_cast<float>(height)));
  view.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(shade, 100, 200));
  view.object_index = cv::Mat(48, 64, CV_32S, cv::Scalar(-1));
  view.object_index(cv::Rect(20, 10, 20, 20)).setTo(0);
  return view;
}

preprocess::ObjectTarget Object() {
  preprocess::ObjectTarget object;
  object.class_id = 4;
  object.cam0_from_obj = geometry::Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.7));
  object.keypoints_in_obj = 0.03 * Eigen::Matrix3Xd::Random(3, 8);
  return object;
}

Batch MakeBatch(int views, uint64_t seed) {
  std::vector<preprocess::ViewInput> inputs;
  for (int v = 0; v < views; ++v)
    inputs.push_back(TopDownView({0.05 * v, 0.0}, 0.7 + 0.05 * v, 0.3 * v, 10));
  preprocess::SampleOptions options;
  options.sampling.points_per_view = 1024;
  std::mt19937_64 rng(seed);
  const std::optional<preprocess::Sample> sample =
      preprocess::BuildSample(inputs, {Object()}, options, rng);
  SYMFM6D_CHECK(sample.has_value(), "no sample");
  return ToBatch(*sample);
}

models::ModelOptions TinyOptions() {
  models::ModelOptions options;
  options.resnet_depth(18).randla_widths({8, 16, 32, 64}).head_width(16);
  return options;
}

TEST(ToBatch, ShapesOfATwoViewSample) {
  const Batch batch = MakeBatch(2, 1);
  EXPECT_EQ(batch.size(), 1);
  EXPECT_EQ(batch.input.rgb.sizes(), (std::vector<int64_t>{1, 2, 3, 48, 64}));
  EXPECT_EQ(batch.input.cld_rgb_nrm.sizes(), (std::vector<int64_t>{1, 9, 2048}));
  EXPECT_EQ(batch.input.cld_xyz[3].sizes(), (std::vector<int64_t>{1, 32, 3}));
  EXPECT_EQ(batch.input.r2p_ds_nei_idx[0].sizes(), (std::vector<int64_t>{1, 2, 256, 16}));
  EXPECT_EQ(batch.input.p2r_up_nei_idx[2].sizes(), (std::vector<int64_t>{1, 2, 24 * 32, 1}));
  EXPECT_EQ(batch.input.choose.sizes(), (std::vector<int64_t>{1, 2, 1, 1024}));
  EXPECT_EQ(batch.targets.kp_offsets.sizes(), (std::vector<int64_t>{1, 2048, 8, 3}));
  EXPECT_EQ(batch.targets.sym_valid.sizes(), (std::vector<int64_t>{1, 2048, 16}));
  // The features' xyz are the layer-0 cloud; rgb is raw 0..255.
  EXPECT_TRUE(
      torch::equal(batch.input.cld_rgb_nrm[0].slice(0, 0, 3).t(), batch.input.cld_xyz[0][0]));
  EXPECT_FLOAT_EQ(batch.input.rgb[0][1][2][5][5].item<float>(), 200.f);
  // Object points carry the class and point − offset = keypoint.
  const torch::Tensor on_object = batch.targets.labels[0] == 4;
  ASSERT_GT(on_object.sum().item<int64_t>(), 100);
  const torch::Tensor kps = batch.input.cld_xyz[0][0].index({on_object}).unsqueeze(1) -
                            batch.targets.kp_offsets[0].index({on_object});
  EXPECT_LT((kps - kps[0]).abs().max().item<float>(), 1e-5);
}

TEST(ToBatch, TheNetworkRunsOnPreprocessedSamples) {
  torch::NoGradGuard no_grad;
  models::PoseNet net = models::CreateModel("symfm6d", TinyOptions());
  net->eval();
  const Batch batch = Collate({MakeBatch(2, 1), MakeBatch(2, 2)});
  ASSERT_EQ(batch.size(), 2);
  const models::ModelOutput out = net->forward(batch.input);
  EXPECT_EQ(out.seg_logits.sizes(), (std::vector<int64_t>{2, 22, 2048}));
  EXPECT_EQ(out.kp_offsets.sizes(), (std::vector<int64_t>{2, 8, 2048, 3}));
  EXPECT_TRUE(torch::isfinite(out.ctr_offsets).all().item<bool>());
  // Batch element 1 alone gives the same output as inside the batch.
  const models::ModelOutput single = net->forward(MakeBatch(2, 2).input);
  EXPECT_LT((single.kp_offsets[0] - out.kp_offsets[1]).abs().max().item<float>(), 1e-4);
  // One view through the single-view model.
  models::PoseNet ffb = models::CreateModel("ffb6d", TinyOptions());
  ffb->eval();
  EXPECT_EQ(ffb->forward(MakeBatch(1, 3).input).seg_logits.sizes(),
            (std::vector<int64_t>{1, 22, 1024}));
}

TEST(Collate, MismatchedSamplesAreAnError) {
  try {
    Collate({MakeBatch(1, 1), MakeBatch(2, 1)});
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("Collate: rgb"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Collate({}), core::Error);
}

}  // namespace
}  // namespace symfm6d::data
