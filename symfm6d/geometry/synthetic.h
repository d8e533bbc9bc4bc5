// Synthetic inputs for tests, benchmarks and the demo: surface samples of simple shapes and
// simulated network votes. Deterministic for a given seed.
#pragma once

#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/geometry/voting.h"

#include <Eigen/Core>

#include <cstdint>

namespace symfm6d::geometry {

/// n points uniformly on the surface of a box of edge lengths `size` (metres) centred at the
/// origin, object frame. 3×n.
Eigen::Matrix3Xd SampleBoxSurface(const Eigen::Vector3d& size, int n, uint64_t seed);
/// n points uniformly on a closed cylinder about z (radius, height in metres), centred. 3×n.
Eigen::Matrix3Xd SampleCylinderSurface(double radius, double height, int n, uint64_t seed);

struct VoteSimulation {
  double noise_sigma = 0.005;     ///< Gaussian vote noise, metres.
  double outlier_fraction = 0.1;  ///< Votes replaced by uniform outliers.
  double outlier_extent = 0.3;    ///< Outliers within ±extent of the target, metres.
  void Check() const;
};

/// Votes of `n` points drawn from `surface_in_obj` (3×M, object frame) for an object at
/// cam_from_obj: each point votes for the centre and each keypoint with noise and outliers, as a
/// trained network would. Offsets are point − target.
ObjectVotes SimulateVotes(const Eigen::Matrix3Xd& surface_in_obj,
                          const Rigid3d& cam_from_obj,
                          const Eigen::Matrix3Xd& keypoints_in_obj,
                          const Eigen::Vector3d& centre_in_obj,
                          int n,
                          const VoteSimulation& simulation,
                          uint64_t seed);

/// Farthest-point sampling of k columns of `points` (3×N, N >= k >= 1), starting from the point
/// farthest from the centroid. Deterministic. 3×k.
Eigen::Matrix3Xd FarthestPointSample(const Eigen::Matrix3Xd& points, int k);

}  // namespace symfm6d::geometry
