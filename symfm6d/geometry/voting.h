// The pose stage for one object: cluster the centre and keypoint votes of its points with mean
// shift and fit the pose to the 9 voted points (docs/method.md §5).
#pragma once

#include "symfm6d/geometry/mean_shift.h"
#include "symfm6d/geometry/pose_fit.h"
#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

#include <vector>

namespace symfm6d::geometry {

/// The votes of one object's foreground points, all in the camera frame (view 0 for multi-view),
/// metres. Offsets are point − target, as the network predicts them.
struct ObjectVotes {
  Eigen::Matrix3Xf points;                         ///< 3×N.
  Eigen::Matrix3Xf centre_offsets;                 ///< 3×N.
  std::vector<Eigen::Matrix3Xf> keypoint_offsets;  ///< K entries of 3×N (K = 8 in the paper).
};

struct VotingResult {
  Rigid3d cam_from_obj;
  Eigen::Vector3f centre_in_cam = Eigen::Vector3f::Zero();
  std::vector<Eigen::Vector3f> keypoints_in_cam;  ///< K voted keypoints.
  std::vector<int32_t> inliers;                   ///< Points of the centre mode.
};

struct VotingOptions {
  MeanShiftOptions mean_shift;  ///< Bandwidth 0.04 m as the reference.
  PoseFitOptions pose_fit;
  void Check() const {
    mean_shift.Check();
    pose_fit.Check();
  }
};

/// Mean shift on the centre votes (point − centre offset) gives the centre and its inliers;
/// mean shift on each keypoint's votes of those inliers gives the keypoints; the least-squares
/// fit of {keypoints, centre} in the object frame (`keypoints_in_obj` K×3 rows then the centre)
/// to the voted ones gives cam_from_obj. Throws on inconsistent sizes or no points.
VotingResult VotePose(const ObjectVotes& votes,
                      const Eigen::Matrix3Xd& keypoints_in_obj,
                      const Eigen::Vector3d& centre_in_obj,
                      const VotingOptions& options = {});

}  // namespace symfm6d::geometry
