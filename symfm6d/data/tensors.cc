#include "symfm6d/data/tensors.h"

#include "symfm6d/core/check.h"
#include "symfm6d/tensor/tensor.h"

#include <algorithm>
#include <string>

namespace symfm6d::data {
namespace {

// `values` as an int64 tensor of `shape`; a size that is not the shape's throws naming the
// tensor, before anything is read.
torch::Tensor IndexTensor(const std::vector<int64_t>& values,
                          std::vector<int64_t> shape,
                          const std::string& name) {
  int64_t count = 1;
  for (const int64_t d : shape) count *= d;
  SYMFM6D_CHECK(static_cast<int64_t>(values.size()) == count, "ToBatch: ", name, " holds ",
                values.size(), " indices, the network's input contract needs ",
                tensor::ShapeString(shape), " = ", count,
                " (was the sample built with other knn / sub_sampling than the model's? "
                "data::ApplyInputContract)");
  return torch::from_blob(const_cast<int64_t*>(values.data()), shape, torch::kInt64).clone();
}

// [V, rows, k] from one index array per view of `rows` x k each.
torch::Tensor StackViews(const std::vector<std::vector<int64_t>>& per_view,
                         int64_t rows,
                         int64_t k,
                         const std::string& name) {
  std::vector<torch::Tensor> views;
  for (size_t v = 0; v < per_view.size(); ++v) {
    views.push_back(IndexTensor(per_view[v], {rows, k}, name + " view " + std::to_string(v)));
  }
  return torch::stack(views);
}

torch::Tensor Points(const Eigen::Matrix3Xf& points) {
  return tensor::PointsToTensor(points).unsqueeze(0);
}

// A row-major Eigen matrix copy of `m` as a float tensor of `shape` (N × cols data).
torch::Tensor RowMajor(const Eigen::MatrixXf& m, std::vector<int64_t> shape) {
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
  return torch::from_blob(const_cast<float*>(r.data()), shape, torch::kFloat32).clone();
}

void CheckSame(const torch::Tensor& a, const torch::Tensor& b, const char* name) {
  SYMFM6D_CHECK(a.sizes().slice(1) == b.sizes().slice(1), "Collate: ", name, " has shape ",
                tensor::ShapeString(a.sizes()), " in the first batch but ",
                tensor::ShapeString(b.sizes()), " in another");
}

}  // namespace

void ApplyInputContract(const models::InputContract& contract, preprocess::SampleOptions& options) {
  contract.Check();
  options.pyramid.num_layers = models::InputContract::kLayers;
  options.pyramid.knn = static_cast<int>(contract.knn);
  options.pyramid.sub_sampling = static_cast<int>(contract.sub_sampling);
  options.fusion.pixels_per_point = static_cast<int>(contract.knn);
  options.fusion.encoder_strides.assign(contract.encoder_strides.begin(),
                                        contract.encoder_strides.end());
  options.fusion.decoder_strides.assign(contract.decoder_strides.begin(),
                                        contract.decoder_strides.end());
}

Batch ToBatch(const preprocess::Sample& sample, const models::InputContract& contract) {
  const int64_t views = sample.num_views, n = sample.points_per_view, total = views * n;
  const int64_t k = contract.knn, sub = contract.sub_sampling;
  constexpr int kLayers = models::InputContract::kLayers;
  SYMFM6D_CHECK(views >= 1 && static_cast<int64_t>(sample.rgb.size()) == views,
                "ToBatch: ", sample.rgb.size(), " images for ", views, " views");
  SYMFM6D_CHECK(
      sample.features.rows() == contract.point_features && sample.features.cols() == total,
      "ToBatch: the sample has ", sample.features.rows(), "x", sample.features.cols(),
      " point features, the network's input contract needs ", contract.point_features, "x", total);
  const preprocess::PointPyramid& p = sample.pyramid;
  SYMFM6D_CHECK(p.xyz.size() == kLayers && p.neighbours.size() == kLayers &&
                    p.pool.size() == kLayers && p.upsample.size() == kLayers,
                "ToBatch: the sample's point pyramid has ", p.xyz.size(),
                " layers, the network's input contract needs ", kLayers);
  SYMFM6D_CHECK(sample.fusion.encoder.size() == kLayers &&
                    sample.fusion.decoder.size() == models::kNumUpFusions,
                "ToBatch: the sample has ", sample.fusion.encoder.size(), " encoder and ",
                sample.fusion.decoder.size(), " decoder fusion stages, the network needs ", kLayers,
                " and ", models::kNumUpFusions);
  Batch batch;
  models::ModelInput& in = batch.input;
  std::vector<torch::Tensor> images;
  for (const cv::Mat& rgb : sample.rgb) {
    SYMFM6D_CHECK(rgb.type() == CV_8UC3 && rgb.isContinuous(),
                  "ToBatch: images must be continuous CV_8UC3");
    images.push_back(torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8)
                         .permute({2, 0, 1})
                         .to(torch::kFloat32));
  }
  in.rgb = torch::stack(images).unsqueeze(0);
  in.cld_rgb_nrm = RowMajor(sample.features, {1, contract.point_features, total});
  int64_t rows = total;
  for (int i = 0; i < kLayers; ++i) {
    const std::string layer = std::to_string(i);
    SYMFM6D_CHECK(p.xyz[i].cols() == rows && rows % (sub * views) == 0, "ToBatch: layer ", i,
                  " of the sample's pyramid has ", p.xyz[i].cols(), " points, the contract (",
                  views, " views, sub_sampling ", sub, ") needs ", rows,
                  ", a multiple of sub_sampling x views");
    const int64_t kept = rows / sub;
    in.cld_xyz[i] = Points(p.xyz[i]);
    in.cld_nei_idx[i] = IndexTensor(p.neighbours[i], {1, rows, k}, "cld_nei_idx" + layer);
    in.cld_sub_idx[i] = IndexTensor(p.pool[i], {1, kept, k}, "cld_sub_idx" + layer);
    in.cld_interp_idx[i] = IndexTensor(p.upsample[i], {1, rows, 1}, "cld_interp_idx" + layer);
    const preprocess::StageFusionIndices& stage = sample.fusion.encoder[i];
    SYMFM6D_CHECK(static_cast<int64_t>(stage.r2p.size()) == views &&
                      static_cast<int64_t>(stage.p2r.size()) == views,
                  "ToBatch: encoder fusion stage ", i, " has indices of ", stage.r2p.size(),
                  " views for ", views);
    in.r2p_ds_nei_idx[i] =
        StackViews(stage.r2p, kept / views, k, "r2p_ds_nei_idx" + layer).unsqueeze(0);
    in.p2r_ds_nei_idx[i] = StackViews(stage.p2r, static_cast<int64_t>(stage.p2r[0].size()), 1,
                                      "p2r_ds_nei_idx" + layer)
                               .unsqueeze(0);
    rows = kept;
  }
  for (int j = 0; j < models::kNumUpFusions; ++j) {
    const std::string stage_name = std::to_string(j);
    const int64_t layer_points = p.xyz[kLayers - 1 - j].cols();
    const preprocess::StageFusionIndices& stage = sample.fusion.decoder[j];
    SYMFM6D_CHECK(static_cast<int64_t>(stage.r2p.size()) == views &&
                      static_cast<int64_t>(stage.p2r.size()) == views,
                  "ToBatch: decoder fusion stage ", j, " has indices of ", stage.r2p.size(),
                  " views for ", views);
    in.r2p_up_nei_idx[j] =
        StackViews(stage.r2p, layer_points / views, k, "r2p_up_nei_idx" + stage_name).unsqueeze(0);
    in.p2r_up_nei_idx[j] = StackViews(stage.p2r, static_cast<int64_t>(stage.p2r[0].size()), 1,
                                      "p2r_up_nei_idx" + stage_name)
                               .unsqueeze(0);
  }
  std::vector<torch::Tensor> choose;
  for (const std::vector<int32_t>& c : sample.choose) {
    SYMFM6D_CHECK(static_cast<int64_t>(c.size()) == n, "ToBatch: ", c.size(),
                  " chosen pixels in a view of ", n, " points");
    choose.push_back(
        torch::from_blob(const_cast<int32_t*>(c.data()), {1, n}, torch::kInt32).to(torch::kInt64));
  }
  in.choose = torch::stack(choose).unsqueeze(0);

  const preprocess::PointTargets& t = sample.targets;
  const int64_t kps = t.num_keypoints, s = t.num_hypotheses;
  Targets& out = batch.targets;
  SYMFM6D_CHECK(static_cast<int64_t>(t.object_of_point.size()) == total,
                "ToBatch: ", t.object_of_point.size(), " object indices for ", total, " points");
  out.labels = torch::from_blob(const_cast<int32_t*>(t.labels.data()), {1, total}, torch::kInt32)
                   .to(torch::kInt64);
  out.instances =
      torch::from_blob(const_cast<int32_t*>(t.object_of_point.data()), {1, total}, torch::kInt32)
          .to(torch::kInt64);
  out.kp_offsets = RowMajor(t.kp_offsets, {1, total, kps, 3});
  out.ctr_offsets = RowMajor(t.ctr_offsets, {1, total, 1, 3});
  // The offsets to every hypothesis, point − hypothesis target, written in one pass: zero in the
  // slots past an object's hypotheses and for the background.
  const int64_t objects = static_cast<int64_t>(t.hypothesis_targets.size());
  for (int64_t o = 0; o < objects; ++o) {
    const int64_t hypotheses = t.HypothesesOf(static_cast<size_t>(o));
    SYMFM6D_CHECK(hypotheses >= 1 && hypotheses <= s, "ToBatch: object ", o, " has ", hypotheses,
                  " hypotheses for ", s, " slots");
  }
  out.sym_kp_offsets = torch::empty({1, total, s, kps, 3});
  out.sym_ctr_offsets = torch::empty({1, total, s, 3});
  out.sym_valid = torch::empty({1, total, s}, torch::kBool);
  float* kp = out.sym_kp_offsets.data_ptr<float>();
  float* ctr = out.sym_ctr_offsets.data_ptr<float>();
  bool* valid = out.sym_valid.data_ptr<bool>();
  for (int64_t i = 0; i < total; ++i) {
    const int32_t o = t.object_of_point[static_cast<size_t>(i)];
    SYMFM6D_CHECK(o < objects, "ToBatch: point ", i, " belongs to object ", o, " of ", objects);
    const int64_t hypotheses = o < 0 ? 0 : t.HypothesesOf(static_cast<size_t>(o));
    const float* point = sample.points.col(i).data();
    for (int64_t h = 0; h < s; ++h, kp += 3 * kps, ctr += 3) {
      valid[i * s + h] = h < hypotheses;
      if (h >= hypotheses) {
        std::fill_n(kp, 3 * kps, 0.f);
        std::fill_n(ctr, 3, 0.f);
        continue;
      }
      const float* target = t.hypothesis_targets[static_cast<size_t>(o)].col(h * (kps + 1)).data();
      for (int64_t k = 0; k <= kps; ++k) {
        float* offset = k < kps ? kp + 3 * k : ctr;
        for (int c = 0; c < 3; ++c) offset[c] = point[c] - target[3 * k + c];
      }
    }
  }
  return batch;
}

Batch Collate(const std::vector<Batch>& batches) {
  SYMFM6D_CHECK(!batches.empty(), "Collate: no batches");
  const c10::Dict<std::string, torch::Tensor> first = batches[0].input.ToDict();
  std::vector<c10::Dict<std::string, torch::Tensor>> dicts;
  for (const Batch& b : batches) dicts.push_back(b.input.ToDict());
  c10::Dict<std::string, torch::Tensor> merged;
  for (const auto& entry : first) {
    std::vector<torch::Tensor> parts;
    for (const auto& d : dicts) {
      CheckSame(entry.value(), d.at(entry.key()), entry.key().c_str());
      parts.push_back(d.at(entry.key()));
    }
    merged.insert(entry.key(), torch::cat(parts));
  }
  Batch out;
  out.input = models::ModelInput::FromDict(merged);
  auto cat = [&](torch::Tensor Targets::*member, const char* name) {
    std::vector<torch::Tensor> parts;
    for (const Batch& b : batches) {
      CheckSame(batches[0].targets.*member, b.targets.*member, name);
      parts.push_back(b.targets.*member);
    }
    out.targets.*member = torch::cat(parts);
  };
  cat(&Targets::labels, "labels");
  cat(&Targets::instances, "instances");
  cat(&Targets::kp_offsets, "kp_offsets");
  cat(&Targets::ctr_offsets, "ctr_offsets");
  cat(&Targets::sym_kp_offsets, "sym_kp_offsets");
  cat(&Targets::sym_ctr_offsets, "sym_ctr_offsets");
  cat(&Targets::sym_valid, "sym_valid");
  return out;
}

Batch ToDevice(const Batch& batch, const torch::Device& device) {
  // CPU → CUDA: page-locked host memory first, then an asynchronous copy (the stream orders it
  // before the kernels that read it). Already pinned tensors (a worker's) are not copied again.
  auto move = [&](const torch::Tensor& t) {
    if (!t.defined()) return t;
    if (device.is_cuda() && t.device().is_cpu())
      return (t.is_pinned() ? t : t.pin_memory()).to(device, /*non_blocking=*/true);
    return t.to(device);
  };
  auto move_all = [&](auto& tensors) {
    for (torch::Tensor& t : tensors) t = move(t);
  };
  Batch out = batch;
  models::ModelInput& in = out.input;
  in.rgb = move(in.rgb);
  in.cld_rgb_nrm = move(in.cld_rgb_nrm);
  move_all(in.cld_xyz);
  move_all(in.cld_nei_idx);
  move_all(in.cld_sub_idx);
  move_all(in.cld_interp_idx);
  move_all(in.r2p_ds_nei_idx);
  move_all(in.p2r_ds_nei_idx);
  move_all(in.r2p_up_nei_idx);
  move_all(in.p2r_up_nei_idx);
  in.choose = move(in.choose);
  Targets& t = out.targets;
  for (torch::Tensor* target : {&t.labels, &t.instances, &t.kp_offsets, &t.ctr_offsets,
                                &t.sym_kp_offsets, &t.sym_ctr_offsets, &t.sym_valid}) {
    *target = move(*target);
  }
  return out;
}

}  // namespace symfm6d::data
