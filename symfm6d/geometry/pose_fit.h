// Least-squares rigid pose from corresponding 3D points (Kabsch / Umeyama without scale).
#pragma once

#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

namespace symfm6d::geometry {

struct PoseFitOptions {
  /// Points whose spread about their centroid is below this (metres) are degenerate.
  double min_spread = 1e-9;
  /// Ratio of the second to the first singular value of the centred source points below which
  /// they count as collinear (no unique rotation).
  double min_singular_ratio = 1e-6;
  void Check() const;
};

/// The rigid transform dst_from_src minimising Σ_i w_i ‖dst_i − (R·src_i + t)‖².
/// src_points, dst_points: 3×N (N >= 3), finite; weights: N non-negative values with a positive
/// sum, or empty for all ones. The reflection case (det < 0) is fixed by flipping the axis of the
/// smallest singular value, as the reference's best_fit_transform does.
/// Throws symfm6d::core::Error on mismatched sizes, fewer than 3 points, non-finite values,
/// negative weights, or collinear / coincident points.
Rigid3d FitRigidTransform(const Eigen::Matrix3Xd& src_points,
                          const Eigen::Matrix3Xd& dst_points,
                          const Eigen::VectorXd& weights = Eigen::VectorXd(),
                          const PoseFitOptions& options = PoseFitOptions());

}  // namespace symfm6d::geometry
