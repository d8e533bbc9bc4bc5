// From network outputs to object poses, as the reference's cal_frame_poses (docs/method.md §5):
// segmentation argmax, mean shift on each class's centre votes, the 0.8·radius centre filter,
// mean shift on each keypoint's votes of the centre's inliers, and the least-squares fit of the
// 8 keypoints and the centre. Beyond the reference: several instances of one class, separated by
// the modes of its centre votes.
#pragma once

#include "symfm6d/geometry/icp.h"
#include "symfm6d/geometry/mean_shift.h"
#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/models/network.h"

#include <Eigen/Core>
#include <torch/torch.h>

#include <map>
#include <vector>

namespace symfm6d::engine {

/// What the pose stage knows of one class.
struct ClassModel {
  Eigen::Matrix3Xd keypoints_in_obj;  ///< 3×K, metres.
  Eigen::Vector3d centre_in_obj = Eigen::Vector3d::Zero();
  double radius = 0.1;            ///< Metres (the reference's radius.txt), for the centre filter.
  Eigen::Matrix3Xd model_points;  ///< 3×P surface samples, object frame (ICP refinement).
};

struct PoseEstimationOptions {
  geometry::MeanShiftOptions mean_shift;  ///< Bandwidth 0.04 m.
  bool centre_filter = true;              ///< The reference's use_ctr_clus_flter.
  double centre_filter_factor = 0.8;      ///< × radius.
  int min_points = 10;                    ///< Fewer points of a class (or instance): no pose.
  bool multi_instance = false;            ///< One pose per centre mode instead of per class.
  double min_instance_fraction =
      0.2;  ///< Multi-instance: modes with at least this share of the class's points.
  void Check() const;
};

struct PoseEstimate {
  int class_id = 0;
  geometry::Rigid3d cam0_from_obj;
  int64_t num_points = 0;  ///< Inliers of the centre mode.
  /// Confidence in [0, 1]: over the class's points, the mean of (segmentation probability of
  /// the point's label) × (share of its k + 1 votes, centre and keypoints, that are inliers of
  /// the modes the pose was fitted to); points outside this instance's centre mode count 0.
  double score = 0;
  /// 3×K: the keypoint modes the pose was fitted to (view 0's frame, metres).
  Eigen::Matrix3Xd voted_keypoints;
};

/// Poses of batch element `b` of `output`; `points` is that element's [N, 3] cloud (view 0's
/// frame, cld_xyz0). Classes absent from `classes` are ignored. An image without detected
/// objects gives an empty list.
std::vector<PoseEstimate> EstimatePoses(const models::ModelOutput& output,
                                        int64_t b,
                                        const torch::Tensor& points,
                                        const std::map<int, ClassModel>& classes,
                                        const PoseEstimationOptions& options = {});

/// Optional refinement beyond the reference: point-to-point ICP of every estimate's model points
/// against the points of batch element `b` segmented as its class within 1.2·radius of the
/// estimated centre (geometry::RefinePoseIcp). Classes without model points are left as they are.
void RefinePosesIcp(std::vector<PoseEstimate>& estimates,
                    const models::ModelOutput& output,
                    int64_t b,
                    const torch::Tensor& points,
                    const std::map<int, ClassModel>& classes,
                    const geometry::IcpOptions& options = {});

}  // namespace symfm6d::engine
