// Unit tests of symfm6d/models: the parity weight rule, options validation, the registry,
// the parameter count, forward shapes and gradients of tiny models, state-dict loading.
#include "symfm6d/core/check.h"
#include "symfm6d/models/network.h"
#include "symfm6d/models/state_dict.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace symfm6d::models {
namespace {

uint32_t FloatBits(float f) {
  uint32_t bits = 0;
  std::memcpy(&bits, &f, sizeof(bits));
  return bits;
}

// ---------------------------------------------------------------------------------------------
// Parity weight rule (worked values of shared/reference/parity/README.md)

TEST(ParityRule, Fnv1aCheckVectors) {
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ULL);
}

struct WorkedValue {
  const char* name;
  std::vector<int64_t> shape;
  int64_t index;
  uint64_t h, z;
  double u;
  uint32_t bits;
  float value;
};

TEST(ParityRule, ReproducesWorkedValues) {
  const std::vector<WorkedValue> rows = {
      {"cnn_pre_stages.0.weight",
       {64, 3, 7, 7},
       0,
       0x86c6d83e612913fcULL,
       0xd3f8a9244b38413aULL,
       0.828013002872467,
       0x3dbfef39u,
       0.0937179998f},
      {"cnn_pre_stages.1.running_var",
       {64},
       5,
       0xb120e745ec8d2756ULL,
       0xb65ae12553f28063ULL,
       0.7123242020606995,
       0x3f9b2d70u,
       1.21232414f},
      {"rgbd_seg_layer.3.conv.bias",
       {22},
       21,
       0x825267fee9c158b2ULL,
       0x8f083c479248910eULL,
       0.5587193965911865,
       0x3c406966u,
       0.0117438789f},
  };
  for (const auto& row : rows) {
    SCOPED_TRACE(row.name);
    const ParityRuleValue r = ParityRuleAt(kParitySalt, row.name, row.shape, row.index);
    EXPECT_EQ(r.h, row.h);
    EXPECT_EQ(r.z, row.z);
    EXPECT_NEAR(r.u, row.u, 1e-15);
    EXPECT_EQ(FloatBits(r.value), row.bits);
    EXPECT_FLOAT_EQ(r.value, row.value);
    // The tensor form gives the same element.
    const torch::Tensor t = ParityRuleTensor(kParitySalt, row.name, row.shape);
    EXPECT_EQ(FloatBits(t.flatten()[row.index].item<float>()), row.bits);
  }
}

TEST(ParityRule, BranchesFollowTheRuleOrder) {
  // dim-1 "weight" → 1 + 0.1 s; other dim-1 → 0.1 s; running_var → 0.5 + u.
  const ParityRuleValue w = ParityRuleAt(kParitySalt, "x.bn.weight", {8}, 3);
  EXPECT_FLOAT_EQ(w.value, static_cast<float>(1.0 + 0.1 * (2.0 * w.u - 1.0)));
  const ParityRuleValue b = ParityRuleAt(kParitySalt, "x.bn.bias", {8}, 3);
  EXPECT_FLOAT_EQ(b.value, static_cast<float>(0.1 * (2.0 * b.u - 1.0)));
  const ParityRuleValue prelu =
      ParityRuleAt(kParitySalt, "cnn_up_stages.0.0.conv.3.weight", {1}, 0);
  EXPECT_GT(prelu.value, 0.9f);
  EXPECT_LT(prelu.value, 1.1f);
  // A [out, in, 1] conv uses fan_in = in.
  const ParityRuleValue conv = ParityRuleAt(kParitySalt, "c.weight", {4, 12, 1}, 0);
  EXPECT_FLOAT_EQ(conv.value, static_cast<float>((2.0 * conv.u - 1.0) * std::sqrt(3.0 / 12.0)));
}

// ---------------------------------------------------------------------------------------------
// Options and registry

ModelOptions TinyOptions() {
  return ModelOptions()
      .n_classes(4)
      .n_keypoints(2)
      .resnet_depth(18)
      .randla_widths({8, 8, 16, 16})
      .head_width(16);
}

void ExpectErrorNaming(const ModelOptions& options, const std::string& option) {
  try {
    PoseNet net(options);
    ADD_FAILURE() << "no throw for invalid " << option;
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find(option), std::string::npos) << e.what();
  }
}

TEST(ModelOptions, InvalidOptionsThrowNamingTheOption) {
  ExpectErrorNaming(TinyOptions().n_classes(0), "n_classes");
  ExpectErrorNaming(TinyOptions().n_keypoints(-1), "n_keypoints");
  ExpectErrorNaming(TinyOptions().resnet_depth(50), "resnet_depth");
  ExpectErrorNaming(TinyOptions().randla_widths({8, 8, 16}), "randla_widths");
  ExpectErrorNaming(TinyOptions().randla_widths({8, 9, 16, 16}), "randla_widths");
  ExpectErrorNaming(TinyOptions().point_features(0), "point_features");
  ExpectErrorNaming(TinyOptions().knn(0), "knn");
  ExpectErrorNaming(TinyOptions().point_rgb_scale(0.0), "point_rgb_scale");
  ExpectErrorNaming(TinyOptions().head_width(0), "head_width");
  ExpectErrorNaming(TinyOptions().psp_dropout(1.0), "psp_dropout");
  ExpectErrorNaming(TinyOptions().up_dropout(-0.1), "up_dropout");
}

TEST(Registry, KnownNamesAndUnknownNameError) {
  EXPECT_EQ(ModelNames(), (std::vector<std::string>{"symfm6d", "ffb6d"}));
  EXPECT_TRUE(CreateModel("symfm6d", TinyOptions())->options().multi_view());
  EXPECT_FALSE(CreateModel("ffb6d", TinyOptions())->options().multi_view());
  try {
    CreateModel("pvn3d", TinyOptions());
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("pvn3d"), std::string::npos) << what;
    EXPECT_NE(what.find("symfm6d"), std::string::npos) << what;
    EXPECT_NE(what.find("ffb6d"), std::string::npos) << what;
  }
}

// ---------------------------------------------------------------------------------------------
// Parameters

TEST(PoseNet, PaperConfigurationHasTheReferenceParameterCount) {
  PoseNet net(ModelOptions().n_classes(22).resnet_depth(34));
  EXPECT_EQ(CountUniqueParameters(*net), 33852972);
  // The shared `final` conv is listed under both reference names, as one tensor.
  const auto params = net->named_parameters();
  ASSERT_NE(params.find("cnn_up_stages.2.0.0.weight"), nullptr);
  ASSERT_NE(params.find("cnn_up_stages.3.1.0.weight"), nullptr);
  EXPECT_TRUE(params["cnn_up_stages.2.0.0.weight"].is_same(params["cnn_up_stages.3.1.0.weight"]));
  EXPECT_TRUE(params["cnn_up_stages.2.0.0.bias"].is_same(params["cnn_up_stages.3.1.0.bias"]));
  int64_t listed = 0;
  for (const auto& item : params) listed += item.value().numel();
  EXPECT_EQ(listed, 33852972 + 64 * 64 + 64);
  // parameters() lists the same entries as named_parameters(), duplicates included.
  EXPECT_EQ(net->parameters().size(), params.size());
  // No SyMFM6D compress layers.
  for (const auto& item : params) {
    EXPECT_EQ(item.key().find("compress"), std::string::npos) << item.key();
  }
}

TEST(PoseNet, ResNet18HasFewerBlocks) {
  PoseNet net(TinyOptions());
  const auto params = net->named_parameters();
  EXPECT_NE(params.find("cnn_ds_stages.0.1.conv1.weight"), nullptr);
  EXPECT_EQ(params.find("cnn_ds_stages.0.2.conv1.weight"), nullptr);
  EXPECT_NE(params.find("cnn_ds_stages.2.1.1.conv2.weight"), nullptr);
  EXPECT_EQ(params.find("cnn_ds_stages.2.1.2.conv2.weight"), nullptr);
}

TEST(PoseNet, PrettyPrint) {
  std::ostringstream stream;
  CreateModel("ffb6d", TinyOptions())->pretty_print(stream);
  EXPECT_EQ(stream.str(),
            "symfm6d::models::PoseNet(n_classes=4, n_keypoints=2, resnet_depth=18, "
            "multi_view=false)");
  std::ostringstream conv;
  ConvBnAct(RandlaConvOptions(8, 16))->pretty_print(conv);
  EXPECT_EQ(conv.str(),
            "symfm6d::models::ConvBnAct(8, 16, dim=2, batch_norm=true, activation=leaky_relu)");
}

// ---------------------------------------------------------------------------------------------
// Gathers

TEST(Gathers, MaxPoolNearestAndViewAwarePixelGathers) {
  // features [1, 2, 4, 1]: channel 0 = 0..3, channel 1 = 10 * (0..3).
  const torch::Tensor f =
      torch::stack({torch::arange(4.0), torch::arange(4.0) * 10}).view({1, 2, 4, 1});
  const torch::Tensor pool_idx = torch::tensor({0, 3, 1, 2}, torch::kLong).view({1, 2, 2});
  const torch::Tensor pooled = GatherMaxPool(f, pool_idx);
  EXPECT_TRUE(torch::equal(pooled.view({2, 2}), torch::tensor({{3.0, 2.0}, {30.0, 20.0}})));
  const torch::Tensor near =
      GatherNearest(f, torch::tensor({2, 2, 0}, torch::kLong).view({1, 3, 1}));
  EXPECT_TRUE(torch::equal(near.view({2, 3}), torch::tensor({{2.0, 2.0, 0.0}, {20.0, 20.0, 0.0}})));

  // Two views of 1×2 one-channel images: view 0 = [1, 2], view 1 = [5, 7]. Each point reads
  // its own view's image.
  const torch::Tensor images = torch::tensor({1.0, 2.0, 5.0, 7.0}).view({2, 1, 1, 2});
  const torch::Tensor r2p = torch::tensor({0, 0, 1, 0}, torch::kLong).view({1, 2, 1, 2});
  EXPECT_TRUE(torch::equal(PixelsToPoints(images, r2p).view({2}), torch::tensor({1.0, 7.0})));
  // Point → pixel: every pixel of both views reads the fused cloud.
  const torch::Tensor p2r = torch::tensor({3, 0, 1, 1}, torch::kLong).view({1, 2, 2, 1});
  const torch::Tensor pixels = PointsToPixels(f, p2r, 1, 2);
  ASSERT_EQ(pixels.sizes(), (std::vector<int64_t>{2, 2, 1, 2}));
  EXPECT_TRUE(torch::equal(pixels.select(1, 0).reshape({4}), torch::tensor({3.0, 0.0, 1.0, 1.0})));
  EXPECT_TRUE(
      torch::equal(pixels.select(1, 1).reshape({4}), torch::tensor({30.0, 0.0, 10.0, 10.0})));
}

// ---------------------------------------------------------------------------------------------
// Forward and backward of tiny models

void CheckForwardBackward(PoseNet& net, const ModelInput& input, int64_t b, int64_t n) {
  net->train();
  const ModelOutput out = net->forward(input);
  const ModelOptions& o = net->options();
  EXPECT_EQ(out.seg_logits.sizes(), (std::vector<int64_t>{b, o.n_classes(), n}));
  EXPECT_EQ(out.kp_offsets.sizes(), (std::vector<int64_t>{b, o.n_keypoints(), n, 3}));
  EXPECT_EQ(out.ctr_offsets.sizes(), (std::vector<int64_t>{b, 1, n, 3}));
  EXPECT_TRUE(torch::isfinite(out.seg_logits).all().item<bool>());
  const torch::Tensor loss =
      out.seg_logits.square().mean() + out.kp_offsets.abs().mean() + out.ctr_offsets.abs().mean();
  loss.backward();
  int64_t without_grad = 0;
  for (const auto& item : net->named_parameters()) {
    if (!item.value().grad().defined()) {
      ++without_grad;
      ADD_FAILURE() << "no gradient reaches " << item.key();
    }
  }
  EXPECT_EQ(without_grad, 0);
}

TEST(PoseNet, TinySingleViewForwardShapesAndGradients) {
  PoseNet net = CreateModel("ffb6d", TinyOptions());
  const ModelInput input = RandomModelInput(2, 1, 32, 32, 256, 16, 9, /*single_view=*/true);
  CheckForwardBackward(net, input, 2, 256);
}

TEST(PoseNet, TinyThreeViewForwardShapesAndGradients) {
  PoseNet net = CreateModel("symfm6d", TinyOptions());
  const ModelInput input = RandomModelInput(1, 3, 32, 40, 256);
  CheckForwardBackward(net, input, 1, 3 * 256);
}

TEST(PoseNet, TinyForward_CUDA) {
  if (!torch::cuda::is_available()) GTEST_SKIP() << "CUDA is not available";
  PoseNet net = CreateModel("symfm6d", TinyOptions());
  net->eval();
  torch::NoGradGuard no_grad;
  const ModelInput input = RandomModelInput(1, 2, 32, 32, 256);
  const ModelOutput cpu = net->forward(input);
  net->to(torch::kCUDA);
  const ModelOutput gpu = net->forward(input.To(torch::kCUDA));
  EXPECT_TRUE(torch::allclose(gpu.seg_logits.cpu(), cpu.seg_logits, 1e-3, 1e-3));
}

TEST(PoseNet, SingleViewLayoutEqualsMultiViewLayoutWithOneView) {
  PoseNet net = CreateModel("symfm6d", TinyOptions());
  net->eval();
  torch::NoGradGuard no_grad;
  const ModelInput multi = RandomModelInput(1, 1, 32, 32, 256);
  ModelInput single = multi;
  single.rgb = multi.rgb.squeeze(1);
  for (int i = 0; i < kNumLayers; ++i) {
    single.r2p_ds_nei_idx[i] = multi.r2p_ds_nei_idx[i].squeeze(1);
    single.p2r_ds_nei_idx[i] = multi.p2r_ds_nei_idx[i].squeeze(1).to(torch::kInt);
  }
  for (int j = 0; j < kNumUpFusions; ++j) {
    single.r2p_up_nei_idx[j] = multi.r2p_up_nei_idx[j].squeeze(1);
    single.p2r_up_nei_idx[j] = multi.p2r_up_nei_idx[j].squeeze(1);
  }
  single.choose = multi.choose.squeeze(1);
  const ModelOutput a = net->forward(multi), b = net->forward(single);
  EXPECT_TRUE(torch::equal(a.seg_logits, b.seg_logits));
  EXPECT_TRUE(torch::equal(a.kp_offsets, b.kp_offsets));
}

// point_rgb_scale multiplies the colour channels (3..5) of the point features and nothing else.
TEST(PoseNet, PointRgbScaleScalesTheColourFeaturesOnly) {
  torch::manual_seed(0);
  PoseNet scaled = CreateModel("symfm6d", TinyOptions().point_rgb_scale(1.0 / 255));
  torch::manual_seed(0);
  PoseNet plain = CreateModel("symfm6d", TinyOptions());
  scaled->eval();
  plain->eval();
  torch::NoGradGuard no_grad;
  const ModelInput input = RandomModelInput(1, 2, 32, 32, 256);
  const torch::Tensor features = input.cld_rgb_nrm.clone();
  ModelInput prescaled = input;
  prescaled.cld_rgb_nrm = input.cld_rgb_nrm.clone();
  prescaled.cld_rgb_nrm.slice(1, 3, 6).div_(255.0);
  const ModelOutput a = scaled->forward(input), b = plain->forward(prescaled);
  EXPECT_TRUE(torch::equal(input.cld_rgb_nrm, features));  // The input is not scaled in place.
  EXPECT_TRUE(torch::allclose(a.kp_offsets, b.kp_offsets, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(a.seg_logits, b.seg_logits, 1e-5, 1e-6));
  EXPECT_FALSE(torch::allclose(plain->forward(input).kp_offsets, b.kp_offsets, 1e-3, 1e-4));
}

// head_xyz: the offset heads read the points' coordinates (3 more input channels); the
// segmentation head does not.
TEST(PoseNet, HeadXyzFeedsTheCoordinatesToTheOffsetHeadsOnly) {
  torch::manual_seed(0);
  PoseNet net = CreateModel("symfm6d", TinyOptions().head_xyz(true));
  PoseNet plain = CreateModel("symfm6d", TinyOptions());
  EXPECT_EQ(net->named_parameters()["kp_ofst_layer.0.conv.weight"].size(1),
            plain->named_parameters()["kp_ofst_layer.0.conv.weight"].size(1) + 3);
  EXPECT_EQ(net->named_parameters()["rgbd_seg_layer.0.conv.weight"].sizes(),
            plain->named_parameters()["rgbd_seg_layer.0.conv.weight"].sizes());
  net->eval();
  torch::NoGradGuard no_grad;
  const ModelInput input = RandomModelInput(1, 2, 32, 32, 256);
  ModelInput moved = input;
  moved.cld_xyz[0] = input.cld_xyz[0] + 0.05;
  // With the coordinate weights of the offset heads zeroed, the coordinates reach the offsets
  // only through the point stream, as in the plain network: the heads' extra path is those 3
  // input channels and nothing else.
  const ModelOutput a = net->forward(input), b = net->forward(moved);
  for (const char* head : {"kp_ofst_layer.0.conv.weight", "ctr_ofst_layer.0.conv.weight"}) {
    torch::Tensor w = net->named_parameters()[head];
    w.slice(1, w.size(1) - 3).zero_();
  }
  const ModelOutput c = net->forward(input), d = net->forward(moved);
  EXPECT_FALSE(torch::allclose(a.kp_offsets, c.kp_offsets, 1e-4, 1e-5));
  EXPECT_FALSE(
      torch::allclose(b.ctr_offsets - a.ctr_offsets, d.ctr_offsets - c.ctr_offsets, 1e-4, 1e-5));
  EXPECT_TRUE(torch::equal(a.seg_logits, c.seg_logits));
}

TEST(PoseNet, ViewsAreProcessedConsistently) {
  // Three identical views whose point→pixel indices point at their own view's points behave
  // like three copies of a one-view scene: the outputs repeat per view.
  PoseNet net = CreateModel("symfm6d", TinyOptions());
  net->eval();
  torch::NoGradGuard no_grad;
  const ModelInput one = RandomModelInput(1, 1, 32, 32, 256);
  ModelInput three;
  auto tile_points = [](const torch::Tensor& t, int64_t per_view_offset) {
    // [1, n, ...] → [1, 3n, ...] view-major; indices shifted by the block offset.
    std::vector<torch::Tensor> parts;
    for (int64_t v = 0; v < 3; ++v) parts.push_back(t + v * per_view_offset);
    return torch::cat(parts, 1);
  };
  three.rgb = one.rgb.expand({1, 3, -1, -1, -1}).contiguous();
  three.cld_rgb_nrm = one.cld_rgb_nrm.repeat({1, 1, 3});
  for (int i = 0; i < kNumLayers; ++i) {
    const int64_t n_i = one.cld_xyz[i].size(1), n_next = one.cld_sub_idx[i].size(1);
    three.cld_xyz[i] = one.cld_xyz[i].repeat({1, 3, 1});
    three.cld_nei_idx[i] = tile_points(one.cld_nei_idx[i], n_i);
    three.cld_sub_idx[i] = tile_points(one.cld_sub_idx[i], n_i);
    three.cld_interp_idx[i] = tile_points(one.cld_interp_idx[i], n_next);
    three.r2p_ds_nei_idx[i] = one.r2p_ds_nei_idx[i].repeat({1, 3, 1, 1});
    std::vector<torch::Tensor> p2r;
    for (int64_t v = 0; v < 3; ++v) p2r.push_back(one.p2r_ds_nei_idx[i] + v * n_next);
    three.p2r_ds_nei_idx[i] = torch::cat(p2r, 1);
  }
  for (int j = 0; j < kNumUpFusions; ++j) {
    const int64_t n_l = one.cld_xyz[kNumLayers - 1 - j].size(1);
    three.r2p_up_nei_idx[j] = one.r2p_up_nei_idx[j].repeat({1, 3, 1, 1});
    std::vector<torch::Tensor> p2r;
    for (int64_t v = 0; v < 3; ++v) p2r.push_back(one.p2r_up_nei_idx[j] + v * n_l);
    three.p2r_up_nei_idx[j] = torch::cat(p2r, 1);
  }
  three.choose = one.choose.repeat({1, 3, 1, 1});
  const ModelOutput a = net->forward(one), c = net->forward(three);
  for (int64_t v = 0; v < 3; ++v) {
    EXPECT_TRUE(torch::allclose(c.seg_logits.narrow(2, v * 256, 256), a.seg_logits, 1e-4, 1e-4))
        << "view " << v;
    EXPECT_TRUE(torch::allclose(c.kp_offsets.narrow(2, v * 256, 256), a.kp_offsets, 1e-4, 1e-4))
        << "view " << v;
  }
}

TEST(PoseNet, RejectsBadInputsNamingTheKey) {
  PoseNet ffb6d = CreateModel("ffb6d", TinyOptions());
  ffb6d->eval();
  torch::NoGradGuard no_grad;
  try {
    ffb6d->forward(RandomModelInput(1, 2, 32, 32, 256));
    FAIL() << "ffb6d accepted two views";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("one view"), std::string::npos) << e.what();
  }
  PoseNet net = CreateModel("symfm6d", TinyOptions());
  net->eval();
  ModelInput input = RandomModelInput(1, 2, 32, 32, 256);
  input.p2r_ds_nei_idx[1] = input.p2r_ds_nei_idx[1].narrow(2, 0, 3);
  try {
    net->forward(input);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("p2r_ds_nei_idx1"), std::string::npos) << e.what();
  }
  input = RandomModelInput(1, 2, 32, 32, 256);
  input.choose = torch::Tensor();
  EXPECT_THROW(net->forward(input), core::Error);
}

TEST(ModelInput, DictRoundTrip) {
  const ModelInput input = RandomModelInput(1, 2, 16, 16, 256);
  const auto dict = input.ToDict();
  EXPECT_EQ(dict.size(), 2u + 5u * kNumLayers + 3u * kNumUpFusions + 1u + 1u);
  const ModelInput back = ModelInput::FromDict(dict);
  EXPECT_TRUE(back.choose.is_same(input.choose));
  EXPECT_TRUE(back.cld_interp_idx[2].is_same(input.cld_interp_idx[2]));
  auto missing = dict.copy();
  EXPECT_EQ(missing.erase("r2p_up_nei_idx1"), 1u);
  try {
    ModelInput::FromDict(missing);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("r2p_up_nei_idx1"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// State dicts

TEST(StateDict, LoadsWithPrefixesAndReportsMismatches) {
  PoseNet source(TinyOptions()), target(TinyOptions());
  FillParityWeights(*source, "some-salt");
  c10::Dict<std::string, torch::Tensor> state;
  for (const auto& item : source->named_parameters())
    state.insert("model." + item.key(), item.value());
  for (const auto& item : source->named_buffers())
    state.insert("module." + item.key(), item.value());
  state.insert("model.ds_compress_r2p_layers.0.conv.weight", torch::zeros({1}));
  const LoadStateDictReport report = LoadStateDict(*target, state);
  EXPECT_TRUE(report.missing.empty());
  EXPECT_GT(report.loaded, 0);
  const auto a = source->named_parameters(), b = target->named_parameters();
  for (const auto& item : a) EXPECT_TRUE(torch::equal(item.value(), b[item.key()])) << item.key();

  auto bad = state.copy();
  bad.insert_or_assign("model.kp_ofst_layer.3.conv.bias", torch::zeros({5}));
  bad.insert("model.not_a_layer.weight", torch::zeros({1}));
  try {
    LoadStateDict(*target, bad);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("kp_ofst_layer.3.conv.bias"), std::string::npos) << what;
    EXPECT_NE(what.find("not_a_layer.weight"), std::string::npos) << what;
  }
  auto partial = state.copy();
  EXPECT_EQ(partial.erase("model.rgbd_seg_layer.0.conv.weight"), 1u);
  EXPECT_THROW(LoadStateDict(*target, partial), core::Error);
  const auto lenient = LoadStateDict(*target, partial, LoadStateDictOptions().strict(false));
  ASSERT_EQ(lenient.missing.size(), 1u);
  EXPECT_EQ(lenient.missing[0], "rgbd_seg_layer.0.conv.weight");
}

TEST(StateDict, ReadsSavedCheckpointDicts) {
  PoseNet source(TinyOptions()), target(TinyOptions());
  FillParityWeights(*source, "checkpoint-salt");
  c10::impl::GenericDict state(c10::StringType::get(), c10::TensorType::get());
  for (const auto& item : source->named_parameters())
    state.insert("model." + item.key(), item.value());
  for (const auto& item : source->named_buffers())
    state.insert("model." + item.key(), item.value());
  c10::impl::GenericDict checkpoint(c10::StringType::get(), c10::AnyType::get());
  checkpoint.insert("epoch", c10::IValue(int64_t{7}));
  checkpoint.insert("state_dict", state);
  const std::string path = testing::TempDir() + "/symfm6d_models_checkpoint.pt";
  {
    const std::vector<char> bytes = torch::pickle_save(checkpoint);
    std::ofstream file(path, std::ios::binary);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  const auto loaded = ReadStateDict(path);
  EXPECT_EQ(loaded.size(), state.size());
  LoadStateDict(*target, loaded);
  const auto a = source->named_parameters(), b = target->named_parameters();
  for (const auto& item : a) EXPECT_TRUE(torch::equal(item.value(), b[item.key()])) << item.key();
  EXPECT_THROW(ReadStateDict(testing::TempDir() + "/does_not_exist.pt"), core::Error);
}

TEST(StateDict, ReadsPythonTorchSave) {
  // Written by tests/models/data/make_torch_save_fixtures.py (Python torch.save, zip format).
  const std::string dir = std::string(SYMFM6D_SOURCE_DIR) + "/tests/models/data/";
  const torch::Tensor weight = torch::arange(6, torch::kFloat).reshape({2, 3}) / 10.0;
  const torch::Tensor bias = torch::tensor({0.5f, -0.5f});
  for (const char* file : {"ffb6d_style_checkpoint.pt", "plain_state_dict.pt"}) {
    SCOPED_TRACE(file);
    const auto state = ReadStateDict(dir + file);
    ASSERT_EQ(state.size(), 2u);
    torch::nn::Module module;
    auto linear = module.register_module("a", torch::nn::Linear(3, 2));
    const LoadStateDictReport report = LoadStateDict(module, state);
    EXPECT_EQ(report.loaded, 2);
    EXPECT_TRUE(torch::equal(linear->weight, weight));
    EXPECT_TRUE(torch::equal(linear->bias, bias));
  }
  // An OrderedDict (model.state_dict() saved as is) cannot be read; the error says what to do.
  try {
    ReadStateDict(dir + "ordered_dict_state.pt");
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("torch.save(dict(state_dict), path)"), std::string::npos)
        << e.what();
  }
}

// Reference checkpoints hold OrderedDicts, which LibTorch 1.13 cannot read: scripts/
// convert_checkpoint.py re-saves them as plain dicts (with the Python of this build's torch).
TEST(StateDict, ConvertScriptMakesReferenceCheckpointsReadable) {
  const std::string source_dir = SYMFM6D_SOURCE_DIR;
  const std::string out_dir = ::testing::TempDir();
  const std::string python = SYMFM6D_PYTHON;
  ASSERT_EQ(std::system((python + " -c 'import torch' 2>/dev/null").c_str()), 0)
      << python << " cannot import torch: run scripts/install_deps.sh";
  // A Lightning-style .ckpt: {"epoch": ..., "state_dict": OrderedDict(model.* → tensor)}.
  const std::string ckpt = out_dir + "/lightning_style.ckpt";
  const std::string make =
      python +
      " -c \"import torch, collections; torch.save({'epoch': 3, "
      "'state_dict': collections.OrderedDict([('model.a.weight', torch.arange(6.).reshape(2, 3) / "
      "10), "
      "('model.a.bias', torch.tensor([0.5, -0.5]))])}, '" +
      ckpt + "')\"";
  ASSERT_EQ(std::system(make.c_str()), 0);
  for (const std::string& input : {source_dir + "/tests/models/data/ordered_dict_state.pt", ckpt}) {
    SCOPED_TRACE(input);
    const std::string converted = out_dir + "/converted.pt";
    const std::string command = python + " " + source_dir + "/scripts/convert_checkpoint.py " +
                                input + " " + converted + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0);
    torch::nn::Module module;
    auto linear = module.register_module("a", torch::nn::Linear(3, 2));
    const LoadStateDictReport report = LoadStateDict(module, ReadStateDict(converted));
    EXPECT_EQ(report.loaded, 2);
    EXPECT_FLOAT_EQ(linear->bias[1].item<float>(), -0.5f);
  }
  EXPECT_NE(
      std::system((python + " " + source_dir + "/scripts/convert_checkpoint.py /no/such/file " +
                   out_dir + "/x.pt 2> /dev/null")
                      .c_str()),
      0);
  // A checkpoint that pickles more than tensors (FFB6D keeps its argparse options) is refused
  // by the weights-only load and converted with --trust.
  const std::string with_object = out_dir + "/with_options.pth.tar";
  ASSERT_EQ(std::system((python +
                         " -c \"import torch, argparse; torch.save({'epoch': 1, "
                         "'args': argparse.Namespace(lr=0.01), 'model_state': "
                         "{'a.bias': torch.tensor([0.25, 0.75])}}, '" +
                         with_object + "')\"")
                            .c_str()),
            0);
  const std::string convert = python + " " + source_dir + "/scripts/convert_checkpoint.py " +
                              with_object + " " + out_dir + "/trusted.pt";
  EXPECT_NE(std::system((convert + " 2> /dev/null").c_str()), 0);
  ASSERT_EQ(std::system((convert + " --trust > /dev/null").c_str()), 0);
  const auto trusted = ReadStateDict(out_dir + "/trusted.pt");
  ASSERT_TRUE(trusted.contains("a.bias"));
  EXPECT_FLOAT_EQ(trusted.at("a.bias")[1].item<float>(), 0.75f);
}

}  // namespace
}  // namespace symfm6d::models
