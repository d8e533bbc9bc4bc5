#include "symfm6d/geometry/voting.h"

#include "symfm6d/core/check.h"

namespace symfm6d::geometry {

VotingResult VotePose(const ObjectVotes& votes,
                      const Eigen::Matrix3Xd& keypoints_in_obj,
                      const Eigen::Vector3d& centre_in_obj,
                      const VotingOptions& options) {
  options.Check();
  const Eigen::Index n = votes.points.cols();
  const size_t k = votes.keypoint_offsets.size();
  SYMFM6D_CHECK(n > 0, "VotePose: the object has no points");
  SYMFM6D_CHECK(votes.centre_offsets.cols() == n, "VotePose: ", n, " points but ",
                votes.centre_offsets.cols(), " centre offsets");
  SYMFM6D_CHECK(static_cast<Eigen::Index>(k) == keypoints_in_obj.cols(), "VotePose: ", k,
                " keypoint vote sets but ", keypoints_in_obj.cols(), " model keypoints");
  for (size_t j = 0; j < k; ++j) {
    SYMFM6D_CHECK(votes.keypoint_offsets[j].cols() == n, "VotePose: keypoint ", j, " has ",
                  votes.keypoint_offsets[j].cols(), " offsets for ", n, " points");
  }

  VotingResult result;
  const Eigen::Matrix3Xf centre_votes = votes.points - votes.centre_offsets;
  MeanShiftResult centre = MeanShift(centre_votes, options.mean_shift);
  SYMFM6D_CHECK(!centre.modes.empty(), "VotePose: no centre mode");
  result.centre_in_cam = centre.modes[0].position;
  result.inliers = std::move(centre.modes[0].inliers);

  const Eigen::Index m = static_cast<Eigen::Index>(result.inliers.size());
  Eigen::Matrix3Xd model(3, k + 1), voted(3, k + 1);
  Eigen::Matrix3Xf kp_votes(3, m);
  for (size_t j = 0; j < k; ++j) {
    for (Eigen::Index i = 0; i < m; ++i) {
      const int32_t p = result.inliers[i];
      kp_votes.col(i) = votes.points.col(p) - votes.keypoint_offsets[j].col(p);
    }
    const MeanShiftResult kp = MeanShift(kp_votes, options.mean_shift);
    result.keypoints_in_cam.push_back(kp.modes[0].position);
    model.col(j) = keypoints_in_obj.col(j);
    voted.col(j) = kp.modes[0].position.cast<double>();
  }
  model.col(k) = centre_in_obj;
  voted.col(k) = result.centre_in_cam.cast<double>();
  result.cam_from_obj = FitRigidTransform(model, voted, Eigen::VectorXd(), options.pose_fit);
  return result;
}

}  // namespace symfm6d::geometry
