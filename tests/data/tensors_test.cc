#include "symfm6d/data/tensors.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/symmetry.h"

#include <gtest/gtest.h>

#include <string>
#include <tuple>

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

preprocess::Sample MakeSample(int views,
                              uint64_t seed,
                              const models::InputContract& contract = {},
                              int points_per_view = 1024) {
  std::vector<preprocess::ViewInput> inputs;
  for (int v = 0; v < views; ++v)
    inputs.push_back(TopDownView({0.05 * v, 0.0}, 0.7 + 0.05 * v, 0.3 * v, 10));
  preprocess::SampleOptions options;
  ApplyInputContract(contract, options);
  options.sampling.points_per_view = points_per_view;
  std::mt19937_64 rng(seed);
  std::optional<preprocess::Sample> sample =
      preprocess::BuildSample(inputs, {Object()}, options, rng);
  SYMFM6D_CHECK(sample.has_value(), "no sample");
  return std::move(*sample);
}

Batch MakeBatch(int views, uint64_t seed) {
  return ToBatch(MakeSample(views, seed), models::InputContract{});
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

// The symmetry-hypothesis offsets are expanded from the objects' hypothesis targets: point −
// offset is hypothesis s of the point's object where it exists, zero and invalid elsewhere.
TEST(ToBatch, ExpandsTheSymmetryHypothesesOfEveryPoint) {
  preprocess::Sample sample = MakeSample(1, 3);
  preprocess::ObjectTarget symmetric = Object();
  symmetric.class_id = 9;
  geometry::ObjectSymmetry symmetry;
  symmetry.continuous.push_back({Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero()});
  symmetric.symmetries = geometry::SymmetryHypotheses(symmetry, 16);
  const std::vector<preprocess::ObjectTarget> objects = {Object(), symmetric};
  const int64_t n = sample.points.cols();
  std::vector<int32_t> object_of_point(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) object_of_point[static_cast<size_t>(i)] = i % 3 - 1;
  sample.targets = preprocess::ComputePointTargets(sample.points, object_of_point, objects, 16);
  const Targets t = ToBatch(sample, models::InputContract{}).targets;
  ASSERT_EQ(t.sym_kp_offsets.sizes(), (std::vector<int64_t>{1, n, 16, 8, 3}));
  ASSERT_EQ(t.sym_ctr_offsets.sizes(), (std::vector<int64_t>{1, n, 16, 3}));
  ASSERT_EQ(t.sym_valid.sizes(), (std::vector<int64_t>{1, n, 16}));
  for (int64_t i = 0; i < 30; ++i) {
    const int o = object_of_point[static_cast<size_t>(i)];
    const int hypotheses = o < 0 ? 0 : sample.targets.HypothesesOf(static_cast<size_t>(o));
    const Eigen::Vector3f point = sample.points.col(i);
    for (int s = 0; s < 16; ++s) {
      ASSERT_EQ(t.sym_valid[0][i][s].item<bool>(), s < hypotheses) << i << " " << s;
      for (int k = 0; k < 9; ++k) {
        const torch::Tensor offset =
            k < 8 ? t.sym_kp_offsets[0][i][s][k] : t.sym_ctr_offsets[0][i][s];
        const Eigen::Vector3f expected =
            s < hypotheses
                ? Eigen::Vector3f(point - sample.targets.hypothesis_targets[o].col(s * 9 + k))
                : Eigen::Vector3f::Zero();
        for (int c = 0; c < 3; ++c)
          ASSERT_EQ(offset[c].item<float>(), expected[c]) << i << " " << s;
      }
    }
  }
  // Slot 0 is the plain target.
  EXPECT_TRUE(torch::equal(t.sym_kp_offsets.select(2, 0), t.kp_offsets));
  EXPECT_TRUE(torch::equal(t.sym_ctr_offsets.select(2, 0), t.ctr_offsets.squeeze(2)));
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

TEST(ToBatch, OtherInputContractsRunEndToEnd) {
  // Neighbours and sub-sampling other than the references' 16 and 4, from preprocessing through
  // ToBatch to the network's output.
  torch::NoGradGuard no_grad;
  for (const auto& [knn, sub_sampling, points_per_view] :
       {std::tuple<int64_t, int64_t, int>{8, 4, 1024}, {32, 4, 1024}, {16, 2, 512}}) {
    SCOPED_TRACE("knn " + std::to_string(knn) + ", sub_sampling " + std::to_string(sub_sampling));
    models::ModelOptions options = TinyOptions();
    options.knn(knn).sub_sampling(sub_sampling);
    const models::InputContract contract = models::InputContractOf(options);
    const preprocess::Sample sample = MakeSample(2, 4, contract, points_per_view);
    const Batch batch = ToBatch(sample, contract);
    EXPECT_EQ(batch.input.cld_nei_idx[0].sizes(),
              (std::vector<int64_t>{1, 2 * points_per_view, knn}));
    EXPECT_EQ(batch.input.cld_sub_idx[0].size(1), 2 * points_per_view / sub_sampling);
    EXPECT_EQ(batch.input.r2p_ds_nei_idx[3].size(3), knn);
    models::PoseNet net = models::CreateModel("symfm6d", options);
    net->eval();
    const models::ModelOutput out = net->forward(batch.input);
    EXPECT_EQ(out.kp_offsets.sizes(), (std::vector<int64_t>{1, 8, 2 * points_per_view, 3}));
    EXPECT_TRUE(torch::isfinite(out.kp_offsets).all().item<bool>());
    // The same sample read under the default contract is refused before an index is read.
    if (knn != 16) {
      try {
        ToBatch(sample, models::InputContract{});
        ADD_FAILURE() << "no throw";
      } catch (const core::Error& e) {
        EXPECT_NE(std::string(e.what()).find("cld_nei_idx0"), std::string::npos) << e.what();
      }
    }
  }
  // Features other than preprocessing's 9 cannot be a contract.
  models::InputContract six;
  six.point_features = 6;
  EXPECT_THROW(six.Check(), core::Error);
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
