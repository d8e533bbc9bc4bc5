#include "symfm6d/geometry/icp.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/kdtree.h"
#include "symfm6d/geometry/pose_fit.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace symfm6d::geometry {

void IcpOptions::Check() const {
  SYMFM6D_CHECK(max_iterations >= 1, "icp.max_iterations must be >= 1");
  SYMFM6D_CHECK(max_distance_m > 0, "icp.max_distance_m must be > 0");
  SYMFM6D_CHECK(trim_fraction >= 0 && trim_fraction < 1, "icp.trim_fraction must be in [0, 1)");
  SYMFM6D_CHECK(min_points >= 3, "icp.min_points must be >= 3");
}

IcpResult RefinePoseIcp(const Rigid3d& cam_from_obj,
                        const Eigen::Matrix3Xd& model_points,
                        const Eigen::Matrix3Xd& observed_points,
                        const IcpOptions& options) {
  options.Check();
  SYMFM6D_CHECK(model_points.cols() >= 3 && model_points.allFinite(),
                "RefinePoseIcp: model points must be >= 3 finite points");
  SYMFM6D_CHECK(observed_points.allFinite(), "RefinePoseIcp: observed points must be finite");
  IcpResult result;
  result.cam_from_obj = cam_from_obj;
  if (observed_points.cols() < options.min_points) return result;
  // Nearest model point of every observed point, found in the object frame (the tree is built
  // once; the observed points move instead).
  const Eigen::Matrix<double, 3, Eigen::Dynamic> model = model_points;
  PointColumnsAdaptor<double> adaptor{&model};
  KdTree3<double> tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();
  const double radius = model_points.colwise().norm().maxCoeff();
  const Eigen::Index n = observed_points.cols();
  std::vector<std::pair<double, Eigen::Index>> matches;  // (squared distance, observed index)
  std::vector<uint32_t> nearest(static_cast<size_t>(n));
  for (int it = 0; it < options.max_iterations; ++it) {
    const Rigid3d obj_from_cam = result.cam_from_obj.Inverse();
    matches.clear();
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d q = obj_from_cam * Eigen::Vector3d(observed_points.col(i));
      uint32_t index = 0;
      double d2 = 0;
      tree.knnSearch(q.data(), 1, &index, &d2);
      if (d2 <= options.max_distance_m * options.max_distance_m) {
        nearest[static_cast<size_t>(i)] = index;
        matches.emplace_back(d2, i);
      }
    }
    std::sort(matches.begin(), matches.end());
    matches.resize(matches.size() - static_cast<size_t>(options.trim_fraction *
                                                        static_cast<double>(matches.size())));
    if (static_cast<int>(matches.size()) < options.min_points) break;
    Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(matches.size()));
    Eigen::Matrix3Xd dst(3, static_cast<Eigen::Index>(matches.size()));
    double sum = 0;
    for (size_t k = 0; k < matches.size(); ++k) {
      src.col(static_cast<Eigen::Index>(k)) = model.col(nearest[matches[k].second]);
      dst.col(static_cast<Eigen::Index>(k)) = observed_points.col(matches[k].second);
      sum += matches[k].first;
    }
    Rigid3d updated;
    try {
      updated = FitRigidTransform(src, dst);
    } catch (const core::Error&) {
      break;  // Degenerate correspondences (e.g. all on one line): keep the pose.
    }
    const Rigid3d step = updated * result.cam_from_obj.Inverse();
    result.cam_from_obj = updated;
    result.iterations = it + 1;
    result.correspondences = static_cast<int>(matches.size());
    result.rms_m = std::sqrt(sum / static_cast<double>(matches.size()));
    const double moved =
        step.translation().norm() +
        radius * RotationAngleDegrees(step.rotation(), Eigen::Matrix3d::Identity()) * M_PI / 180;
    if (moved < options.min_step_m) break;
  }
  return result;
}

}  // namespace symfm6d::geometry
