#include "symfm6d/geometry/pose_fit.h"

#include "symfm6d/core/check.h"

#include <Eigen/SVD>

namespace symfm6d::geometry {

void PoseFitOptions::Check() const {
  SYMFM6D_CHECK(min_spread >= 0, "PoseFitOptions.min_spread must be >= 0");
  SYMFM6D_CHECK(min_singular_ratio >= 0 && min_singular_ratio < 1,
                "PoseFitOptions.min_singular_ratio must be in [0, 1)");
}

Rigid3d FitRigidTransform(const Eigen::Matrix3Xd& src_points,
                          const Eigen::Matrix3Xd& dst_points,
                          const Eigen::VectorXd& weights,
                          const PoseFitOptions& options) {
  options.Check();
  const Eigen::Index n = src_points.cols();
  SYMFM6D_CHECK(dst_points.cols() == n, "FitRigidTransform: ", n, " source points but ",
                dst_points.cols(), " destination points");
  SYMFM6D_CHECK(n >= 3, "FitRigidTransform: needs at least 3 correspondences, got ", n);
  SYMFM6D_CHECK_FINITE(src_points, "FitRigidTransform: source points");
  SYMFM6D_CHECK_FINITE(dst_points, "FitRigidTransform: destination points");
  Eigen::VectorXd w = weights.size() == 0 ? Eigen::VectorXd::Ones(n) : weights;
  SYMFM6D_CHECK(w.size() == n, "FitRigidTransform: ", w.size(), " weights for ", n, " points");
  SYMFM6D_CHECK_FINITE(w, "FitRigidTransform: weights");
  SYMFM6D_CHECK((w.array() >= 0).all(), "FitRigidTransform: weights must be non-negative");
  const double w_sum = w.sum();
  SYMFM6D_CHECK(w_sum > 0, "FitRigidTransform: weights sum to zero");

  const Eigen::Vector3d src_mean = src_points * w / w_sum;
  const Eigen::Vector3d dst_mean = dst_points * w / w_sum;
  const Eigen::Matrix3Xd src_c = src_points.colwise() - src_mean;
  const Eigen::Matrix3Xd dst_c = dst_points.colwise() - dst_mean;

  // Degeneracy is a property of both point sets: either collinear makes R ambiguous.
  for (const Eigen::Matrix3Xd* centred : {&src_c, &dst_c}) {
    const Eigen::Matrix3d scatter = (*centred) * w.asDiagonal() * centred->transpose() / w_sum;
    const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(scatter).singularValues();
    SYMFM6D_CHECK(std::sqrt(sv(0)) > options.min_spread,
                  "FitRigidTransform: all points coincide (no rotation can be fitted)");
    SYMFM6D_CHECK(
        sv(1) > options.min_singular_ratio * options.min_singular_ratio * sv(0) &&
            std::sqrt(sv(1)) > options.min_spread,
        "FitRigidTransform: points are collinear (at least 3 non-collinear points needed)");
  }

  // H = Σ w_i src_i dst_iᵀ; R = V Uᵀ with the reflection fix.
  const Eigen::Matrix3d H = src_c * w.asDiagonal() * dst_c.transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d V = svd.matrixV();
  Eigen::Matrix3d R = V * svd.matrixU().transpose();
  if (R.determinant() < 0) {
    V.col(2) *= -1;
    R = V * svd.matrixU().transpose();
  }
  return Rigid3d::Unchecked(R, dst_mean - R * src_mean);
}

}  // namespace symfm6d::geometry
