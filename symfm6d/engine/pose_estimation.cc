#include "symfm6d/engine/pose_estimation.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/geometry/pose_fit.h"
#include "symfm6d/tensor/tensor.h"

#include <limits>

namespace symfm6d::engine {

void PoseEstimationOptions::Check() const {
  mean_shift.Check();
  SYMFM6D_CHECK(centre_filter_factor > 0, "pose.centre_filter_factor must be > 0");
  SYMFM6D_CHECK(min_points >= 3, "pose.min_points must be >= 3, got ", min_points);
  SYMFM6D_CHECK(min_instance_fraction > 0 && min_instance_fraction <= 1,
                "pose.min_instance_fraction must be in (0, 1]");
}

std::vector<PoseEstimate> EstimatePoses(const models::ModelOutput& output,
                                        int64_t b,
                                        const torch::Tensor& points,
                                        const std::map<int, ClassModel>& classes,
                                        const PoseEstimationOptions& options) {
  options.Check();
  torch::NoGradGuard no_grad;
  const int64_t n = points.size(0);
  SYMFM6D_CHECK_SHAPE(points, {n, 3});
  SYMFM6D_CHECK(b >= 0 && b < output.seg_logits.size(0), "EstimatePoses: no batch element ", b);
  SYMFM6D_CHECK(output.seg_logits.size(2) == n, "EstimatePoses: ", output.seg_logits.size(2),
                " segmented points but a cloud of ", n);
  const torch::Tensor labels_t =
      output.seg_logits[b].argmax(0).to(torch::kCPU, torch::kInt64).contiguous();
  const int64_t* labels = labels_t.data_ptr<int64_t>();
  // The segmentation probability of each point's label.
  const torch::Tensor label_prob_t =
      std::get<0>(torch::softmax(output.seg_logits[b].to(torch::kCPU, torch::kFloat), 0).max(0));
  const torch::Tensor label_prob_c = label_prob_t.contiguous();
  const float* label_prob = label_prob_c.data_ptr<float>();
  const Eigen::Matrix3Xf cloud = tensor::TensorToPoints(points);
  const Eigen::Matrix3Xf centre_votes = cloud - tensor::TensorToPoints(output.ctr_offsets[b][0]);
  const int64_t k = output.kp_offsets.size(1);
  std::vector<Eigen::Matrix3Xf> kp_votes;
  for (int64_t j = 0; j < k; ++j)
    kp_votes.push_back(cloud - tensor::TensorToPoints(output.kp_offsets[b][j]));

  // Points of every known class; centre of each class from its strongest centre mode.
  std::map<int, std::vector<int32_t>> members;
  for (int64_t i = 0; i < n; ++i) {
    if (labels[i] > 0 && classes.count(static_cast<int>(labels[i])) > 0) {
      members[static_cast<int>(labels[i])].push_back(static_cast<int32_t>(i));
    }
  }
  auto gather = [](const Eigen::Matrix3Xf& all, const std::vector<int32_t>& idx) {
    Eigen::Matrix3Xf out(3, static_cast<Eigen::Index>(idx.size()));
    for (size_t i = 0; i < idx.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = all.col(idx[i]);
    return out;
  };
  if (options.centre_filter && !members.empty()) {
    // The class centres: the strongest centre mode of every class, and in multi-instance mode
    // every mode with a large enough share.
    std::vector<std::pair<int, Eigen::Vector3f>> centres;
    for (const auto& [cls, idx] : members) {
      const geometry::MeanShiftResult ms =
          geometry::MeanShift(gather(centre_votes, idx), options.mean_shift);
      for (size_t m = 0; m < ms.modes.size(); ++m) {
        const double share =
            static_cast<double>(ms.modes[m].support()) / static_cast<double>(idx.size());
        if (m > 0 && (!options.multi_instance || share < options.min_instance_fraction)) break;
        centres.emplace_back(cls, ms.modes[m].position);
      }
    }
    // Every foreground point goes to the class of the nearest centre if its vote is within
    // factor·radius of it, else it is dropped.
    std::map<int, std::vector<int32_t>> filtered;
    for (const auto& [cls, idx] : members) {
      for (const int32_t i : idx) {
        int best = -1;
        float best_distance = std::numeric_limits<float>::infinity();
        for (const auto& [other, centre] : centres) {
          const float d = (centre_votes.col(i) - centre).norm();
          if (d < best_distance) {
            best_distance = d;
            best = other;
          }
        }
        if (best > 0 && best_distance < options.centre_filter_factor * classes.at(best).radius) {
          filtered[best].push_back(i);
        }
      }
    }
    members = std::move(filtered);
  }

  std::vector<PoseEstimate> estimates;
  for (const auto& [cls, idx] : members) {
    if (static_cast<int>(idx.size()) < options.min_points) continue;
    const ClassModel& model = classes.at(cls);
    SYMFM6D_CHECK(model.keypoints_in_obj.cols() == k, "EstimatePoses: class ", cls, " has ",
                  model.keypoints_in_obj.cols(), " model keypoints, the network predicts ", k);
    const geometry::MeanShiftResult centre =
        geometry::MeanShift(gather(centre_votes, idx), options.mean_shift);
    for (size_t m = 0; m < centre.modes.size(); ++m) {
      const geometry::MeanShiftMode& mode = centre.modes[m];
      const double share = static_cast<double>(mode.support()) / static_cast<double>(idx.size());
      if (m > 0 && (!options.multi_instance || share < options.min_instance_fraction)) break;
      if (mode.support() < options.min_points) break;
      std::vector<int32_t> inliers;
      for (const int32_t local : mode.inliers) inliers.push_back(idx[local]);
      Eigen::Matrix3Xd model_points(3, k + 1), voted(3, k + 1);
      // Per inlier: how many of its k + 1 votes (centre and keypoints) lie in the chosen modes.
      std::vector<int> agreeing(inliers.size(), 1);
      for (int64_t j = 0; j < k; ++j) {
        const geometry::MeanShiftResult kp =
            geometry::MeanShift(gather(kp_votes[j], inliers), options.mean_shift);
        model_points.col(j) = model.keypoints_in_obj.col(j);
        voted.col(j) = kp.modes[0].position.cast<double>();
        for (const int32_t local : kp.modes[0].inliers) ++agreeing[static_cast<size_t>(local)];
      }
      double evidence = 0;
      for (size_t i = 0; i < inliers.size(); ++i) {
        evidence += label_prob[inliers[i]] * agreeing[i] / static_cast<double>(k + 1);
      }
      model_points.col(k) = model.centre_in_obj;
      voted.col(k) = mode.position.cast<double>();
      PoseEstimate estimate;
      estimate.class_id = cls;
      estimate.num_points = mode.support();
      estimate.score = evidence / static_cast<double>(idx.size());
      estimate.voted_keypoints = voted.leftCols(k);
      try {
        estimate.cam0_from_obj = geometry::FitRigidTransform(model_points, voted);
      } catch (const core::Error&) {
        continue;  // Degenerate votes (all keypoints in one place): no pose for this instance.
      }
      estimates.push_back(estimate);
    }
  }
  return estimates;
}

void RefinePosesIcp(std::vector<PoseEstimate>& estimates,
                    const models::ModelOutput& output,
                    int64_t b,
                    const torch::Tensor& points,
                    const std::map<int, ClassModel>& classes,
                    const geometry::IcpOptions& options) {
  if (estimates.empty()) return;
  torch::NoGradGuard no_grad;
  const torch::Tensor labels_t =
      output.seg_logits[b].argmax(0).to(torch::kCPU, torch::kInt64).contiguous();
  const int64_t* labels = labels_t.data_ptr<int64_t>();
  const Eigen::Matrix3Xd cloud = tensor::TensorToPoints(points).cast<double>();
  for (PoseEstimate& estimate : estimates) {
    const auto it = classes.find(estimate.class_id);
    if (it == classes.end() || it->second.model_points.cols() < 3) continue;
    const ClassModel& model = it->second;
    const Eigen::Vector3d centre = estimate.cam0_from_obj * model.centre_in_obj;
    std::vector<Eigen::Index> members;
    for (Eigen::Index i = 0; i < cloud.cols(); ++i) {
      if (labels[i] == estimate.class_id && (cloud.col(i) - centre).norm() < 1.2 * model.radius)
        members.push_back(i);
    }
    Eigen::Matrix3Xd observed(3, static_cast<Eigen::Index>(members.size()));
    for (size_t k = 0; k < members.size(); ++k)
      observed.col(static_cast<Eigen::Index>(k)) = cloud.col(members[k]);
    const geometry::IcpResult icp =
        geometry::RefinePoseIcp(estimate.cam0_from_obj, model.model_points, observed, options);
    SYMFM6D_LOG_DEBUG(
        "ICP class {}: {} observed points, {} iterations, {} correspondences, "
        "rms {:.4f} m, moved {:.4f} m",
        estimate.class_id, observed.cols(), icp.iterations, icp.correspondences, icp.rms_m,
        (icp.cam_from_obj.translation() - estimate.cam0_from_obj.translation()).norm());
    estimate.cam0_from_obj = icp.cam_from_obj;
  }
}

}  // namespace symfm6d::engine
