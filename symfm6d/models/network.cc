#include "symfm6d/models/network.h"

#include "symfm6d/core/check.h"
#include "symfm6d/tensor/tensor.h"

#include <c10/core/CPUAllocator.h>
#include <torch/version.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <mutex>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace symfm6d::models {
namespace {

namespace nn = torch::nn;

std::string Key(const char* stem, int index) { return stem + std::to_string(index); }

/// Calls fn(key, tensor&) for every input tensor, in the order the reference forward reads them.
template <typename Input, typename Fn>
void ForEachInput(Input& in, Fn&& fn) {
  fn(std::string("rgb"), in.rgb);
  fn(std::string("cld_rgb_nrm"), in.cld_rgb_nrm);
  for (int i = 0; i < kNumLayers; ++i) {
    fn(Key("cld_xyz", i), in.cld_xyz[i]);
    fn(Key("cld_nei_idx", i), in.cld_nei_idx[i]);
    fn(Key("cld_sub_idx", i), in.cld_sub_idx[i]);
    fn(Key("p2r_ds_nei_idx", i), in.p2r_ds_nei_idx[i]);
    fn(Key("r2p_ds_nei_idx", i), in.r2p_ds_nei_idx[i]);
  }
  for (int j = 0; j < kNumUpFusions; ++j) {
    fn(Key("cld_interp_idx", kNumLayers - 1 - j), in.cld_interp_idx[kNumLayers - 1 - j]);
    fn(Key("p2r_up_nei_idx", j), in.p2r_up_nei_idx[j]);
    fn(Key("r2p_up_nei_idx", j), in.r2p_up_nei_idx[j]);
  }
  fn(Key("cld_interp_idx", 0), in.cld_interp_idx[0]);
  fn(std::string("choose"), in.choose);
}

torch::Tensor AsLong(const torch::Tensor& t) {
  return t.scalar_type() == torch::kLong ? t : t.to(torch::kLong);
}

/// Adds the view axis (V = 1) to a single-view tensor with `single_dim` dimensions.
torch::Tensor WithViewAxis(const torch::Tensor& t, int64_t single_dim) {
  return t.dim() == single_dim ? t.unsqueeze(1) : t;
}

void CheckDefined(const torch::Tensor& t, const std::string& key) {
  SYMFM6D_CHECK(t.defined(), "model input '", key, "' is not set");
}

nn::Sequential Head(int64_t in_channels, int64_t width, int64_t out_channels) {
  nn::Sequential head;
  head->push_back(ConvBnAct(ConvBnActOptions(in_channels, width, 1)));
  head->push_back(ConvBnAct(ConvBnActOptions(width, width, 1)));
  head->push_back(ConvBnAct(ConvBnActOptions(width, width, 1)));
  head->push_back(ConvBnAct(
      ConvBnActOptions(width, out_channels, 1).batch_norm(false).activation(Activation::kNone)));
  return head;
}

ConvBnAct Fusion(int64_t in_channels, int64_t out_channels) {
  return ConvBnAct(ConvBnActOptions(in_channels, out_channels, 2));
}

template <typename Holder>
nn::ModuleList RegisterList(nn::Module& parent,
                            const std::string& name,
                            const std::vector<Holder>& modules) {
  nn::ModuleList list;
  for (const auto& m : modules) list->push_back(m);
  return parent.register_module(name, list);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// ModelInput

ModelInput ModelInput::FromDict(const c10::Dict<std::string, torch::Tensor>& dict) {
  ModelInput in;
  ForEachInput(in, [&](const std::string& key, torch::Tensor& t) {
    SYMFM6D_CHECK(dict.contains(key), "model input dict has no key '", key, "'");
    t = dict.at(key);
  });
  return in;
}

ModelInput ModelInput::FromGenericDict(const c10::Dict<c10::IValue, c10::IValue>& dict) {
  c10::Dict<std::string, torch::Tensor> typed;
  for (const auto& entry : dict) {
    if (entry.key().isString() && entry.value().isTensor()) {
      typed.insert(entry.key().toStringRef(), entry.value().toTensor());
    }
  }
  return FromDict(typed);
}

c10::Dict<std::string, torch::Tensor> ModelInput::ToDict() const {
  c10::Dict<std::string, torch::Tensor> dict;
  ForEachInput(*this, [&](const std::string& key, const torch::Tensor& t) {
    if (t.defined()) dict.insert(key, t);
  });
  return dict;
}

ModelInput ModelInput::To(const torch::Device& device) const {
  ModelInput out = *this;
  ForEachInput(out, [&](const std::string&, torch::Tensor& t) {
    if (t.defined()) t = t.to(device);
  });
  return out;
}

std::vector<std::string> ModelInput::Keys() {
  std::vector<std::string> keys;
  ModelInput dummy;
  ForEachInput(dummy, [&](const std::string& key, torch::Tensor&) { keys.push_back(key); });
  return keys;
}

ModelInput RandomModelInput(int64_t batch,
                            int64_t views,
                            int64_t height,
                            int64_t width,
                            int64_t points_per_view,
                            int64_t knn,
                            int64_t point_features,
                            bool single_view_layout) {
  SYMFM6D_CHECK(batch > 0 && views > 0 && knn > 0 && point_features > 0,
                "RandomModelInput: batch, views, knn and point_features must be > 0");
  SYMFM6D_CHECK(height > 0 && width > 0 && height % 8 == 0 && width % 8 == 0,
                "RandomModelInput: height and width must be positive multiples of 8, got ", height,
                "x", width);
  SYMFM6D_CHECK(points_per_view > 0 && points_per_view % 256 == 0,
                "RandomModelInput: points_per_view must be a positive multiple of 256, got ",
                points_per_view);
  SYMFM6D_CHECK(!single_view_layout || views == 1,
                "RandomModelInput: single_view_layout needs views == 1, got ", views);
  const int64_t b = batch, v = views, n = views * points_per_view;
  auto idx = [&](int64_t high, std::vector<int64_t> shape) {
    return torch::randint(0, high, shape, torch::TensorOptions().dtype(torch::kLong));
  };
  ModelInput in;
  in.rgb = torch::rand({b, v, 3, height, width}) * 255.0;
  in.cld_rgb_nrm = torch::randn({b, point_features, n});
  for (int i = 0; i < kNumLayers; ++i) {
    const int64_t n_i = n >> (2 * i), n_next = n_i / 4;
    const int64_t hw = (height / kEncoderStrides[i]) * (width / kEncoderStrides[i]);
    in.cld_xyz[i] = torch::randn({b, n_i, 3});
    in.cld_nei_idx[i] = idx(n_i, {b, n_i, knn});
    in.cld_sub_idx[i] = idx(n_i, {b, n_next, knn});
    in.cld_interp_idx[i] = idx(n_next, {b, n_i, 1});
    in.r2p_ds_nei_idx[i] = idx(hw, {b, v, n_next / v, knn});
    in.p2r_ds_nei_idx[i] = idx(n_next, {b, v, hw, 1});
  }
  for (int j = 0; j < kNumUpFusions; ++j) {
    const int64_t n_l = n >> (2 * (kNumLayers - 1 - j));
    const int64_t hw = (height / kDecoderStrides[j]) * (width / kDecoderStrides[j]);
    in.r2p_up_nei_idx[j] = idx(hw, {b, v, n_l / v, knn});
    in.p2r_up_nei_idx[j] = idx(n_l, {b, v, hw, 1});
  }
  in.choose = idx(height * width, {b, v, 1, points_per_view});
  if (single_view_layout) {
    in.rgb = in.rgb.squeeze(1);
    for (auto& t : in.r2p_ds_nei_idx) t = t.squeeze(1);
    for (auto& t : in.p2r_ds_nei_idx) t = t.squeeze(1);
    for (auto& t : in.r2p_up_nei_idx) t = t.squeeze(1);
    for (auto& t : in.p2r_up_nei_idx) t = t.squeeze(1);
    in.choose = in.choose.squeeze(1);
  }
  return in;
}

// ---------------------------------------------------------------------------------------------
// PoseNet

void ValidateModelOptions(const ModelOptions& o) {
  SYMFM6D_CHECK(o.n_classes() >= 1, "ModelOptions: n_classes must be >= 1, got ", o.n_classes());
  SYMFM6D_CHECK(o.n_keypoints() >= 1, "ModelOptions: n_keypoints must be >= 1, got ",
                o.n_keypoints());
  SYMFM6D_CHECK(o.resnet_depth() == 18 || o.resnet_depth() == 34,
                "ModelOptions: resnet_depth must be 18 or 34, got ", o.resnet_depth());
  SYMFM6D_CHECK(static_cast<int>(o.randla_widths().size()) == kNumLayers,
                "ModelOptions: randla_widths must have ", kNumLayers, " entries, got ",
                o.randla_widths().size());
  for (const int64_t d : o.randla_widths()) {
    SYMFM6D_CHECK(d >= 2 && d % 2 == 0,
                  "ModelOptions: randla_widths entries must be even and >= 2, got ", d);
  }
  SYMFM6D_CHECK(o.point_features() >= 1, "ModelOptions: point_features must be >= 1, got ",
                o.point_features());
  SYMFM6D_CHECK(o.knn() >= 1, "ModelOptions: knn must be >= 1, got ", o.knn());
  SYMFM6D_CHECK(o.sub_sampling() >= 1, "ModelOptions: sub_sampling must be >= 1, got ",
                o.sub_sampling());
  SYMFM6D_CHECK(o.point_rgb_scale() > 0 && std::isfinite(o.point_rgb_scale()),
                "ModelOptions: point_rgb_scale must be > 0, got ", o.point_rgb_scale());
  SYMFM6D_CHECK(o.point_features() >= 6 || o.point_rgb_scale() == 1.0,
                "ModelOptions: point_rgb_scale needs colour channels 3..5 (point_features >= 6)");
  SYMFM6D_CHECK(o.head_width() >= 1, "ModelOptions: head_width must be >= 1, got ", o.head_width());
  SYMFM6D_CHECK(o.psp_dropout() >= 0.0 && o.psp_dropout() < 1.0,
                "ModelOptions: psp_dropout must be in [0, 1), got ", o.psp_dropout());
  SYMFM6D_CHECK(o.up_dropout() >= 0.0 && o.up_dropout() < 1.0,
                "ModelOptions: up_dropout must be in [0, 1), got ", o.up_dropout());
}

PoseNetImpl::PoseNetImpl(const ModelOptions& options) : options_(options) {
  ValidateModelOptions(options_);
  const std::vector<int64_t>& d = options_.randla_widths();
  const std::vector<int64_t> blocks = ResNetBlocks(options_.resnet_depth());

  // Image stream: ResNet stem, layer1, layer2, layer3+layer4 (stride 1), PSP.
  cnn_pre_ = register_module(
      "cnn_pre_stages",
      nn::Sequential(nn::Conv2d(nn::Conv2dOptions(3, 64, 7).stride(2).padding(3).bias(false)),
                     SyncBatchNorm2d(64), nn::ReLU(),
                     nn::MaxPool2d(nn::MaxPool2dOptions(3).stride(2).padding(1))));
  rndla_pre_ = register_module(
      "rndla_pre_stages", ConvBnAct(RandlaConvOptions(options_.point_features(), 8, /*dim=*/1)));

  cnn_ds_.push_back(MakeResNetLayer(64, 64, blocks[0], 1));
  cnn_ds_.push_back(MakeResNetLayer(64, 128, blocks[1], 2));
  cnn_ds_.push_back(
      MakeChain(MakeResNetLayer(128, 256, blocks[2], 1), MakeResNetLayer(256, 512, blocks[3], 1)));
  cnn_ds_.push_back(MakeChain(PspModule(512, 1024, std::vector<int64_t>{1, 2, 3, 6}),
                              nn::Dropout2d(options_.psp_dropout())));
  RegisterList(*this, "cnn_ds_stages", cnn_ds_);

  // Point stream encoder: fc0 gives 8 channels; layer i outputs 2·d[i].
  int64_t d_in = 8;
  for (int i = 0; i < kNumLayers; ++i) {
    rndla_ds_.push_back(DilatedResBlock(d_in, d[i]));
    d_in = 2 * d[i];
  }
  RegisterList(*this, "rndla_ds_stages", rndla_ds_);

  // Encoder fusion: image channels c_i, point channels c_p.
  const std::array<int64_t, kNumLayers> ds_rgb = {64, 128, 512, 1024};
  for (int i = 0; i < kNumLayers; ++i) {
    const int64_t ci = ds_rgb[i], cp = 2 * d[i];
    ds_r2p_pre_.push_back(Fusion(ci, cp));
    ds_r2p_fuse_.push_back(Fusion(2 * cp, cp));
    ds_p2r_pre_.push_back(Fusion(cp, ci));
    ds_p2r_fuse_.push_back(Fusion(2 * ci, ci));
  }
  RegisterList(*this, "ds_fuse_r2p_pre_layers", ds_r2p_pre_);
  RegisterList(*this, "ds_fuse_r2p_fuse_layers", ds_r2p_fuse_);
  RegisterList(*this, "ds_fuse_p2r_pre_layers", ds_p2r_pre_);
  RegisterList(*this, "ds_fuse_p2r_fuse_layers", ds_p2r_fuse_);

  // Image decoder: up_1, up_2, final (H/2), up_3 + final (H). `final` is one shared module.
  const Chain final_conv = MakeChain(nn::Conv2d(nn::Conv2dOptions(64, 64, 1).bias(true)),
                                     nn::LogSoftmax(nn::LogSoftmaxOptions(1)));
  cnn_up_.push_back(MakeChain(PspUpsample(1024, 256), nn::Dropout2d(options_.up_dropout())));
  cnn_up_.push_back(MakeChain(PspUpsample(256, 64), nn::Dropout2d(options_.up_dropout())));
  cnn_up_.push_back(MakeChain(final_conv));
  cnn_up_.push_back(MakeChain(PspUpsample(64, 64), final_conv));
  RegisterList(*this, "cnn_up_stages", cnn_up_);

  // Point decoder: input [skip, up-sampled]; skips of layers 2, 1, 0 and the raw layer-0 block.
  const std::array<int, kNumLayers> skip = {2, 1, 0, 0};
  int64_t prev = 2 * d[kNumLayers - 1];
  for (int j = 0; j < kNumLayers; ++j) {
    const int64_t width = 2 * d[skip[j]];
    rndla_up_.push_back(ConvBnAct(RandlaConvOptions(prev + width, width)));
    prev = width;
  }
  RegisterList(*this, "rndla_up_stages", rndla_up_);

  const std::array<int64_t, kNumUpFusions> up_rgb = {256, 64, 64};
  for (int j = 0; j < kNumUpFusions; ++j) {
    const int64_t ci = up_rgb[j], cp = 2 * d[skip[j]];
    up_r2p_pre_.push_back(Fusion(ci, cp));
    up_r2p_fuse_.push_back(Fusion(2 * cp, cp));
    up_p2r_pre_.push_back(Fusion(cp, ci));
    up_p2r_fuse_.push_back(Fusion(2 * ci, ci));
  }
  RegisterList(*this, "up_fuse_r2p_pre_layers", up_r2p_pre_);
  RegisterList(*this, "up_fuse_r2p_fuse_layers", up_r2p_fuse_);
  RegisterList(*this, "up_fuse_p2r_pre_layers", up_p2r_pre_);
  RegisterList(*this, "up_fuse_p2r_fuse_layers", up_p2r_fuse_);

  // Heads on [CNN 64, point 2·d[0]].
  // Heads on [CNN 64, point 2·d[0]] (+ xyz for the offset heads with head_xyz).
  const int64_t feat = 64 + 2 * d[0], hw = options_.head_width();
  const int64_t offset_feat = feat + (options_.head_xyz() ? 3 : 0);
  seg_head_ = register_module("rgbd_seg_layer", Head(feat, hw, options_.n_classes()));
  ctr_head_ = register_module("ctr_ofst_layer", Head(offset_feat, hw, 3));
  kp_head_ = register_module("kp_ofst_layer", Head(offset_feat, hw, 3 * options_.n_keypoints()));
}

ModelOutput PoseNetImpl::forward(const ModelInput& input) {
  using tensor::CheckShape;
  ForEachInput(input, [](const std::string& key, const torch::Tensor& t) { CheckDefined(t, key); });
  const torch::Tensor rgb = WithViewAxis(input.rgb, 4);
  CheckShape(rgb, {-1, -1, 3, -1, -1}, "rgb");
  const int64_t b = rgb.size(0), v = rgb.size(1), height = rgb.size(3), width = rgb.size(4);
  SYMFM6D_CHECK(options_.multi_view() || v == 1,
                "this model (multi_view = false, FFB6D) takes one view, got rgb with ", v);
  SYMFM6D_CHECK(height % 8 == 0 && width % 8 == 0,
                "rgb height and width must be multiples of 8, got ", height, "x", width);
  CheckShape(input.cld_rgb_nrm, {b, options_.point_features(), -1}, "cld_rgb_nrm");
  const int64_t n = input.cld_rgb_nrm.size(2);
  SYMFM6D_CHECK(n % v == 0, "cld_rgb_nrm has ", n, " points, not divisible by ", v, " views");
  const int64_t k = options_.knn();

  // Canonical index tensors (int64, with view axis) and their shape checks.
  std::array<int64_t, kNumLayers + 1> pts;
  for (int i = 0; i < kNumLayers; ++i) pts[i] = input.cld_xyz[i].size(1);
  pts[kNumLayers] = input.cld_sub_idx[kNumLayers - 1].size(1);
  SYMFM6D_CHECK(pts[0] == n, "cld_xyz0 has ", pts[0], " points, cld_rgb_nrm ", n);
  std::array<torch::Tensor, kNumLayers> nei, sub, interp, r2p_ds, p2r_ds;
  for (int i = 0; i < kNumLayers; ++i) {
    const std::string s = std::to_string(i);
    SYMFM6D_CHECK(pts[i + 1] % v == 0, "layer ", i + 1, " has ", pts[i + 1],
                  " points, not divisible by ", v, " views");
    const int64_t hw = (height / kEncoderStrides[i]) * (width / kEncoderStrides[i]);
    CheckShape(input.cld_xyz[i], {b, pts[i], 3}, "cld_xyz" + s);
    nei[i] = AsLong(input.cld_nei_idx[i]);
    CheckShape(nei[i], {b, pts[i], k}, "cld_nei_idx" + s);
    sub[i] = AsLong(input.cld_sub_idx[i]);
    CheckShape(sub[i], {b, pts[i + 1], k}, "cld_sub_idx" + s);
    interp[i] = AsLong(input.cld_interp_idx[i]);
    CheckShape(interp[i], {b, pts[i], 1}, "cld_interp_idx" + s);
    r2p_ds[i] = WithViewAxis(AsLong(input.r2p_ds_nei_idx[i]), 3);
    CheckShape(r2p_ds[i], {b, v, pts[i + 1] / v, k}, "r2p_ds_nei_idx" + s);
    p2r_ds[i] = WithViewAxis(AsLong(input.p2r_ds_nei_idx[i]), 3);
    CheckShape(p2r_ds[i], {b, v, hw, 1}, "p2r_ds_nei_idx" + s);
  }
  std::array<torch::Tensor, kNumUpFusions> r2p_up, p2r_up;
  for (int j = 0; j < kNumUpFusions; ++j) {
    const std::string s = std::to_string(j);
    const int64_t layer_pts = pts[kNumLayers - 1 - j];
    const int64_t hw = (height / kDecoderStrides[j]) * (width / kDecoderStrides[j]);
    r2p_up[j] = WithViewAxis(AsLong(input.r2p_up_nei_idx[j]), 3);
    CheckShape(r2p_up[j], {b, v, layer_pts / v, k}, "r2p_up_nei_idx" + s);
    p2r_up[j] = WithViewAxis(AsLong(input.p2r_up_nei_idx[j]), 3);
    CheckShape(p2r_up[j], {b, v, hw, 1}, "p2r_up_nei_idx" + s);
  }
  const torch::Tensor choose = WithViewAxis(AsLong(input.choose), 3);
  CheckShape(choose, {b, v, 1, n / v}, "choose");

  // Stems.
  torch::Tensor rgb_emb =
      cnn_pre_->forward(rgb.reshape({b * v, 3, height, width}).contiguous(cnn_memory_format_));
  torch::Tensor point_features = input.cld_rgb_nrm;
  if (options_.point_rgb_scale() != 1.0) {
    point_features = point_features.clone();
    point_features.slice(1, 3, 6).mul_(options_.point_rgb_scale());
  }
  torch::Tensor p_emb = rndla_pre_->forward(point_features).unsqueeze(3);  // [B, 8, N, 1]

  // Encoder with fusion. Both directions read the other stream's pre-fusion features.
  std::vector<torch::Tensor> skips;  // raw layer-0 block output, then fused layer outputs
  for (int i = 0; i < kNumLayers; ++i) {
    const torch::Tensor rgb0 = cnn_ds_[i]->forward(rgb_emb);  // [B·V, c_i, h, w]
    const torch::Tensor encoded = rndla_ds_[i]->forward(p_emb, input.cld_xyz[i], nei[i]);
    const torch::Tensor p0 = GatherMaxPool(encoded, sub[i]);  // [B, c_p, N_{i+1}, 1]
    if (i == 0) skips.push_back(encoded);

    const torch::Tensor p2r =
        PointsToPixels(ds_p2r_pre_[i]->forward(p0), p2r_ds[i], rgb0.size(2), rgb0.size(3));
    rgb_emb = ds_p2r_fuse_[i]->forward(torch::cat({rgb0, p2r}, 1));
    const torch::Tensor r2p = ds_r2p_pre_[i]->forward(PixelsToPoints(rgb0, r2p_ds[i]));
    p_emb = ds_r2p_fuse_[i]->forward(torch::cat({p0, r2p}, 1));
    skips.push_back(p_emb);
  }

  // Decoder with fusion.
  for (int j = 0; j < kNumUpFusions; ++j) {
    const int layer = kNumLayers - 1 - j;
    const torch::Tensor rgb0 = cnn_up_[j]->forward(rgb_emb);
    const torch::Tensor up = GatherNearest(p_emb, interp[layer]);
    const torch::Tensor p0 = rndla_up_[j]->forward(torch::cat({skips[layer], up}, 1));

    const torch::Tensor p2r =
        PointsToPixels(up_p2r_pre_[j]->forward(p0), p2r_up[j], rgb0.size(2), rgb0.size(3));
    rgb_emb = up_p2r_fuse_[j]->forward(torch::cat({rgb0, p2r}, 1));
    const torch::Tensor r2p = up_r2p_pre_[j]->forward(PixelsToPoints(rgb0, r2p_up[j]));
    p_emb = up_r2p_fuse_[j]->forward(torch::cat({p0, r2p}, 1));
  }

  // Full resolution, no fusion.
  rgb_emb = cnn_up_[kNumUpFusions]->forward(rgb_emb);  // [B·V, 64, H, W]
  const torch::Tensor up = GatherNearest(p_emb, interp[0]);
  p_emb = rndla_up_[kNumUpFusions]->forward(torch::cat({skips[0], up}, 1)).squeeze(3);

  const int64_t c = rgb_emb.size(1), n_v = n / v;
  const torch::Tensor rgb_points = rgb_emb.reshape({b, v, c, height * width})
                                       .gather(3, choose.expand({b, v, c, n_v}))
                                       .permute({0, 2, 1, 3})
                                       .reshape({b, c, n});
  const torch::Tensor features = torch::cat({rgb_points, p_emb}, 1);  // [B, 64 + 2·d0, N]

  ModelOutput out;
  out.seg_logits = seg_head_->forward(features);
  const torch::Tensor offset_features =
      options_.head_xyz()
          ? torch::cat({features, 10.0 * input.cld_xyz[0].permute({0, 2, 1}).to(features.dtype())},
                       1)
          : features;
  out.kp_offsets = kp_head_->forward(offset_features)
                       .view({b, options_.n_keypoints(), 3, n})
                       .permute({0, 1, 3, 2})
                       .contiguous();
  out.ctr_offsets =
      ctr_head_->forward(offset_features).view({b, 1, 3, n}).permute({0, 1, 3, 2}).contiguous();
  return out;
}

void PoseNetImpl::pretty_print(std::ostream& stream) const {
  stream << "symfm6d::models::PoseNet(n_classes=" << options_.n_classes()
         << ", n_keypoints=" << options_.n_keypoints()
         << ", resnet_depth=" << options_.resnet_depth()
         << ", multi_view=" << (options_.multi_view() ? "true" : "false") << ")";
}

void PoseNetImpl::FuseBatchNorm() {
  SYMFM6D_CHECK(!is_training(), "FuseBatchNorm needs eval mode (call eval() first): folding uses ",
                "the running statistics");
  torch::NoGradGuard no_grad;
  if (const auto* bn = cnn_pre_->ptr(1)->as<nn::BatchNorm2dImpl>()) {
    const auto* conv = cnn_pre_->ptr(0)->as<nn::Conv2dImpl>();
    SYMFM6D_CHECK(conv != nullptr, "FuseBatchNorm: unexpected cnn_pre_stages layout");
    cnn_pre_ = replace_module(
        "cnn_pre_stages",
        nn::Sequential(
            FoldBatchNorm(*conv, *bn), nn::Identity(),
            nn::ReLU(std::dynamic_pointer_cast<nn::ReLUImpl>(cnn_pre_->ptr(2))),
            nn::MaxPool2d(std::dynamic_pointer_cast<nn::MaxPool2dImpl>(cnn_pre_->ptr(3)))));
  }
  for (const auto& module : modules(/*include_self=*/false)) {
    if (auto* block = module->as<BasicBlockImpl>()) block->FuseBatchNorm();
    if (auto* up = module->as<PspUpsampleImpl>()) up->FuseBatchNorm();
    if (auto* conv = module->as<ConvBnActImpl>()) conv->FuseBatchNorm();
  }
  for (const auto& item : named_modules("", /*include_self=*/false)) {
    SYMFM6D_CHECK(item.value()->as<nn::BatchNorm1dImpl>() == nullptr &&
                      item.value()->as<nn::BatchNorm2dImpl>() == nullptr,
                  "FuseBatchNorm: batch norm '", item.key(), "' was not folded");
  }
  // New convolutions are contiguous: re-apply the memory format.
  set_cnn_memory_format(cnn_memory_format_);
}

void PoseNetImpl::set_cnn_memory_format(torch::MemoryFormat format) {
  SYMFM6D_CHECK(
      format == torch::MemoryFormat::Contiguous || format == torch::MemoryFormat::ChannelsLast,
      "set_cnn_memory_format: only Contiguous and ChannelsLast are supported");
  cnn_memory_format_ = format;
  torch::NoGradGuard no_grad;
  std::vector<std::shared_ptr<nn::Module>> roots = {cnn_pre_.ptr()};
  for (const auto& m : cnn_ds_) roots.push_back(m.ptr());
  for (const auto& m : cnn_up_) roots.push_back(m.ptr());
  for (const auto& m : ds_p2r_fuse_) roots.push_back(m.ptr());
  for (const auto& m : up_p2r_fuse_) roots.push_back(m.ptr());
  for (const auto& root : roots) {
    for (const auto& module : root->modules()) {
      if (auto* conv = module->as<nn::Conv2dImpl>()) {
        conv->weight.set_data(conv->weight.contiguous(format));
      }
    }
  }
}

void PoseNetImpl::set_reordered_upsampling(bool reordered) {
  for (const auto& module : modules(/*include_self=*/false)) {
    if (auto* psp = module->as<PspModuleImpl>()) psp->set_reordered(reordered);
    if (auto* up = module->as<PspUpsampleImpl>()) up->set_reordered(reordered);
  }
}

PoseNet FoldedForInference(const PoseNet& net, const InferenceOptions& options) {
  PoseNet folded(net->options());
  {
    torch::NoGradGuard no_grad;
    const auto source_params = net->named_parameters();
    const auto source_buffers = net->named_buffers();
    const torch::Device device = source_params.is_empty() ? torch::Device(torch::kCPU)
                                                          : source_params.begin()->value().device();
    folded->to(device);
    for (auto& item : folded->named_parameters()) {
      item.value().copy_(source_params[item.key()]);
    }
    for (auto& item : folded->named_buffers()) {
      item.value().copy_(source_buffers[item.key()]);
    }
  }
  folded->eval();
  folded->set_cnn_memory_format(options.cnn_memory_format());
  if (options.fold_batch_norm()) folded->FuseBatchNorm();
  return folded;
}

// ---------------------------------------------------------------------------------------------
// CPU buffer cache

namespace {

class CachingCpuAllocator final : public c10::Allocator {
 public:
  static constexpr size_t kMinBytes = size_t{1} << 20;
  static constexpr size_t kAlignment = 64;

  /// Never destroyed: tensors may outlive static destruction order.
  static CachingCpuAllocator& Get() {
    static auto* allocator = new CachingCpuAllocator();
    return *allocator;
  }

  // The context is the data pointer itself (LibTorch's raw_allocate requires it); the block
  // size is looked up on release.
  // LibTorch 2.x: allocate is non-const and copy_data must be given.
#if TORCH_VERSION_MAJOR >= 2
  c10::DataPtr allocate(size_t n) override {
#else
  c10::DataPtr allocate(size_t n) const override {
#endif
    const bool cacheable = n >= kMinBytes;
    const size_t size = cacheable ? RoundUp(n) : std::max<size_t>(n, 1);
    void* data = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (cacheable && enabled_) {
        auto& list = free_[size];
        if (!list.empty()) {
          data = list.back();
          list.pop_back();
          cached_bytes_ -= size;
          ++hits_;
        } else {
          ++misses_;
        }
      }
    }
    if (data == nullptr) {
      data = std::aligned_alloc(kAlignment, (size + kAlignment - 1) / kAlignment * kAlignment);
      SYMFM6D_CHECK(data != nullptr, "CPU buffer cache: out of memory allocating ", n, " bytes");
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      live_[data] = cacheable ? size : 0;
    }
    return {data, data, &Release, c10::Device(c10::kCPU)};
  }

  c10::DeleterFnPtr raw_deleter() const override { return &Release; }
#if TORCH_VERSION_MAJOR >= 2
  void copy_data(void* dest, const void* src, std::size_t count) const override {
    default_copy_data(dest, src, count);
  }
#endif

  void SetEnabled(bool enabled, size_t max_cached_bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    enabled_ = enabled;
    max_cached_bytes_ = max_cached_bytes;
  }

  void Trim() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [size, list] : free_) {
      for (void* p : list) std::free(p);
      list.clear();
    }
    cached_bytes_ = 0;
  }

  CpuBufferCacheStats Stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return {hits_, misses_, cached_bytes_};
  }

 private:
  /// Eight size classes per power of two.
  static size_t RoundUp(size_t n) {
    size_t power = 1;
    while (power < n) power <<= 1;
    const size_t step = std::max<size_t>(power / 8, 4096);
    return (n + step - 1) / step * step;
  }

  static void Release(void* data) { Get().Park(data); }

  void Park(void* data) {
    if (data == nullptr) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = live_.find(data);
      const size_t size = it != live_.end() ? it->second : 0;
      if (it != live_.end()) live_.erase(it);
      if (size > 0 && enabled_ && cached_bytes_ + size <= max_cached_bytes_) {
        free_[size].push_back(data);
        cached_bytes_ += size;
        return;
      }
    }
    std::free(data);
  }

  mutable std::mutex mutex_;
  mutable std::unordered_map<size_t, std::vector<void*>> free_;
  mutable std::unordered_map<void*, size_t> live_;  ///< Cache size class, 0: not cacheable.
  mutable size_t cached_bytes_ = 0;
  mutable int64_t hits_ = 0, misses_ = 0;
  bool enabled_ = false;
  size_t max_cached_bytes_ = 0;
};

}  // namespace

void SetCpuBufferCache(bool enabled, size_t max_cached_bytes) {
  static std::once_flag installed;
  std::call_once(installed, [] { c10::SetCPUAllocator(&CachingCpuAllocator::Get(), 1); });
  CachingCpuAllocator::Get().SetEnabled(enabled, max_cached_bytes);
}

void TrimCpuBufferCache() { CachingCpuAllocator::Get().Trim(); }

CpuBufferCacheStats GetCpuBufferCacheStats() { return CachingCpuAllocator::Get().Stats(); }

int64_t CountUniqueParameters(const torch::nn::Module& module) {
  std::unordered_set<const void*> seen;
  int64_t count = 0;
  for (const auto& p : module.parameters()) {
    if (seen.insert(p.unsafeGetTensorImpl()).second) count += p.numel();
  }
  return count;
}

// ---------------------------------------------------------------------------------------------
// Registry

namespace {

struct ModelEntry {
  const char* name;
  bool multi_view;
};

constexpr ModelEntry kModelTable[] = {
    {"symfm6d", true},
    {"ffb6d", false},
};

}  // namespace

std::vector<std::string> ModelNames() {
  std::vector<std::string> names;
  for (const auto& entry : kModelTable) names.emplace_back(entry.name);
  return names;
}

PoseNet CreateModel(const std::string& name, const ModelOptions& options) {
  for (const auto& entry : kModelTable) {
    if (name == entry.name) {
      ModelOptions o = options;
      o.multi_view(entry.multi_view);
      return PoseNet(o);
    }
  }
  std::ostringstream known;
  for (const auto& entry : kModelTable) known << (known.tellp() > 0 ? ", " : "") << entry.name;
  SYMFM6D_THROW("unknown model '", name, "'; known models: ", known.str());
}

}  // namespace symfm6d::models
