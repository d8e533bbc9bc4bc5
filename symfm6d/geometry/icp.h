// Point-to-point ICP: refines an object pose against observed points (the segmented part of the
// fused cloud). Only the visible side of an object is observed, so correspondences go from the
// observed points to their nearest model points, farther ones than max_distance are dropped, and
// the worst trim_fraction of the rest as well.
#pragma once

#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

namespace symfm6d::geometry {

struct IcpOptions {
  int max_iterations = 20;
  double max_distance_m = 0.02;  ///< Correspondences farther than this are ignored.
  double trim_fraction = 0.1;    ///< The worst share of the remaining ones is ignored too.
  double min_step_m = 1e-5;      ///< Stop when the pose moves less (translation + radius·angle).
  int min_points = 10;           ///< Fewer correspondences: stop (and keep the pose).
  void Check() const;
};

struct IcpResult {
  Rigid3d cam_from_obj;
  int iterations = 0;
  int correspondences = 0;  ///< In the last iteration.
  double rms_m = 0;         ///< RMS distance of the last correspondences.
};

/// Refines `cam_from_obj` so that `model_points` (3×M, object frame, metres) fit
/// `observed_points` (3×N, camera frame). Returns the initial pose unchanged when there are too
/// few correspondences. Throws on non-finite input or bad options.
IcpResult RefinePoseIcp(const Rigid3d& cam_from_obj,
                        const Eigen::Matrix3Xd& model_points,
                        const Eigen::Matrix3Xd& observed_points,
                        const IcpOptions& options = IcpOptions());

}  // namespace symfm6d::geometry
