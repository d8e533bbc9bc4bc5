#include "symfm6d/preprocess/sampling.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <random>

namespace symfm6d::preprocess {

void PointSamplingOptions::Check() const {
  SYMFM6D_CHECK(points_per_view >= 1, "PointSamplingOptions.points_per_view must be >= 1, got ",
                points_per_view);
  SYMFM6D_CHECK(min_points >= 1, "PointSamplingOptions.min_points must be >= 1, got ", min_points);
}

std::optional<std::vector<int32_t>> SampleViewPixels(const std::vector<int32_t>& valid_pixels,
                                                     const PointSamplingOptions& options,
                                                     std::mt19937_64& rng) {
  options.Check();
  const size_t n = valid_pixels.size(), wanted = static_cast<size_t>(options.points_per_view);
  if (n < static_cast<size_t>(options.min_points)) return std::nullopt;
  std::vector<int32_t> chosen;
  chosen.reserve(wanted);
  if (n > wanted) {
    // A uniformly random subset in pixel order (the reference shuffles a 0/1 mask): Floyd's
    // algorithm draws it with one random number per chosen pixel, not one per valid pixel.
    std::vector<uint8_t> keep(n, 0);
    for (size_t j = n - wanted; j < n; ++j) {
      const size_t t = std::uniform_int_distribution<size_t>(0, j)(rng);
      keep[keep[t] ? j : t] = 1;
    }
    for (size_t i = 0; i < n; ++i) {
      if (keep[i]) chosen.push_back(valid_pixels[i]);
    }
  } else {
    for (size_t i = 0; i < wanted; ++i) chosen.push_back(valid_pixels[i % n]);
  }
  std::shuffle(chosen.begin(), chosen.end(), rng);
  return chosen;
}

PointTargets ComputePointTargets(const Eigen::Matrix3Xf& points_in_cam0,
                                 const std::vector<int32_t>& object_of_point,
                                 const std::vector<ObjectTarget>& objects,
                                 int num_hypotheses) {
  const Eigen::Index n = points_in_cam0.cols();
  SYMFM6D_CHECK(static_cast<Eigen::Index>(object_of_point.size()) == n, "ComputePointTargets: ", n,
                " points but ", object_of_point.size(), " object indices");
  SYMFM6D_CHECK(num_hypotheses >= 1, "ComputePointTargets: num_hypotheses must be >= 1");
  const int k = objects.empty() ? 0 : static_cast<int>(objects[0].keypoints_in_obj.cols());
  const int s_max = num_hypotheses;
  PointTargets out;
  out.num_keypoints = k;
  out.num_hypotheses = s_max;
  // Per object: every hypothesis's keypoints then centre in view 0's frame.
  out.hypothesis_targets.resize(objects.size());
  for (size_t o = 0; o < objects.size(); ++o) {
    const ObjectTarget& object = objects[o];
    SYMFM6D_CHECK(object.class_id > 0, "ComputePointTargets: object ", o, " has class id ",
                  object.class_id);
    SYMFM6D_CHECK(object.keypoints_in_obj.cols() == k, "ComputePointTargets: object ", o, " has ",
                  object.keypoints_in_obj.cols(), " keypoints, object 0 has ", k);
    std::vector<geometry::Rigid3d> hypotheses = object.symmetries;
    if (hypotheses.empty()) hypotheses.push_back(geometry::Rigid3d());
    SYMFM6D_CHECK(static_cast<int>(hypotheses.size()) <= s_max, "ComputePointTargets: object ", o,
                  " (class ", object.class_id, ") has ", hypotheses.size(),
                  " symmetry hypotheses but only ", s_max, " slots");
    Eigen::Matrix3Xd model(3, k + 1);
    model << object.keypoints_in_obj, object.centre_in_obj;
    Eigen::Matrix3Xf& targets = out.hypothesis_targets[o];
    targets.resize(3, static_cast<Eigen::Index>(hypotheses.size()) * (k + 1));
    for (size_t s = 0; s < hypotheses.size(); ++s) {
      targets.middleCols(static_cast<Eigen::Index>(s) * (k + 1), k + 1) =
          (object.cam0_from_obj * hypotheses[s]).TransformFloat(model.cast<float>());
    }
  }
  out.labels.assign(n, 0);
  out.object_of_point = object_of_point;
  out.kp_offsets = Eigen::MatrixXf::Zero(n, 3 * k);
  out.ctr_offsets = Eigen::MatrixXf::Zero(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int32_t o = object_of_point[i];
    if (o < 0) continue;
    SYMFM6D_CHECK(o < static_cast<int32_t>(objects.size()), "ComputePointTargets: point ", i,
                  " belongs to object ", o, " of ", objects.size());
    out.labels[i] = objects[o].class_id;
    const Eigen::Vector3f p = points_in_cam0.col(i);
    const Eigen::Matrix3Xf& t = out.hypothesis_targets[o];
    for (int j = 0; j < k; ++j) out.kp_offsets.block<1, 3>(i, 3 * j) = (p - t.col(j)).transpose();
    out.ctr_offsets.row(i) = (p - t.col(k)).transpose();
  }
  return out;
}

}  // namespace symfm6d::preprocess
