// Per-view point sampling and per-point training targets (docs/method.md §2, §3).
#pragma once

#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

namespace symfm6d::preprocess {

struct PointSamplingOptions {
  int points_per_view = 12800;  ///< The reference's 480·640/24.
  int min_points = 400;         ///< Views with fewer valid pixels are rejected.
  void Check() const;
};

/// Picks points_per_view entries of `valid_pixels` (the linear indices of pixels with depth):
/// a random subset when there are more, every one repeated cyclically ("wrap" padding) when there
/// are fewer, then shuffled, as the reference. nullopt when fewer than min_points are valid.
std::optional<std::vector<int32_t>> SampleViewPixels(const std::vector<int32_t>& valid_pixels,
                                                     const PointSamplingOptions& options,
                                                     std::mt19937_64& rng);

/// One annotated object of a sample, in view 0's camera frame.
struct ObjectTarget {
  int class_id = 0;  ///< > 0.
  geometry::Rigid3d cam0_from_obj;
  Eigen::Matrix3Xd keypoints_in_obj;  ///< 3×K (8 SIFT-FPS keypoints in the paper).
  Eigen::Vector3d centre_in_obj = Eigen::Vector3d::Zero();
  /// obj_from_obj symmetry hypotheses, identity first (geometry::SymmetryHypotheses); empty or
  /// {identity} for objects without symmetry.
  std::vector<geometry::Rigid3d> symmetries;
};

/// Per-point targets of a sample with N points, K keypoints and S hypothesis slots. The offsets
/// to the symmetry hypotheses (N × S × (K + 1) × 3, 59 MB for a 3-view sample) are not stored:
/// they are point − hypothesis_targets[object_of_point], expanded where they are consumed
/// (data::ToBatch).
struct PointTargets {
  std::vector<int32_t> labels;           ///< N class ids, 0 = background.
  std::vector<int32_t> object_of_point;  ///< N indices into the sample's objects, −1 = background.
  Eigen::MatrixXf kp_offsets;  ///< N × 3K: point − keypoint k at columns 3k..3k+2; 0 off-object.
  Eigen::MatrixXf ctr_offsets;  ///< N × 3: point − centre; 0 off-object.
  /// Per object o: 3 × (S_o·(K + 1)), view 0's frame, metres: hypothesis s (symmetry s applied
  /// to the object, identity first) has its K keypoints at columns s·(K + 1)..s·(K + 1) + K − 1
  /// and its centre at column s·(K + 1) + K. S_o <= S; slots past S_o are invalid.
  std::vector<Eigen::Matrix3Xf> hypothesis_targets;
  int num_keypoints = 0, num_hypotheses = 0;
  /// S_o of object o.
  int HypothesesOf(size_t object) const {
    return static_cast<int>(hypothesis_targets[object].cols()) / (num_keypoints + 1);
  }
};

/// Targets for `points_in_cam0` (3×N, metres) where `object_of_point[i]` is the index into
/// `objects` of the object point i belongs to, or −1 for background. Offsets are point − target
/// (so point − offset recovers the target exactly up to float rounding). `num_hypotheses` S >= 1
/// slots; an object with more symmetries than S is an error. Throws on inconsistent sizes.
PointTargets ComputePointTargets(const Eigen::Matrix3Xf& points_in_cam0,
                                 const std::vector<int32_t>& object_of_point,
                                 const std::vector<ObjectTarget>& objects,
                                 int num_hypotheses = 16);

}  // namespace symfm6d::preprocess
