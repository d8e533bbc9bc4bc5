// Gaussian mean-shift clustering of 3D votes.
//
// Semantics follow the reference (FFB6D/SyMFM6D MeanShiftTorch): every vote is shifted over the
// fixed vote set with the Gaussian kernel exp(−½‖x − v‖²/h²) until the largest shift is below
// tolerance_factor·h (at most max_iterations); the mode is the converged point with the most
// converged points within h, and its inliers are the votes that converged within h of it.
//
// MeanShiftExact() is that algorithm (O(N²) per iteration; for tests and small N).
// MeanShift() gives the same modes without the quadratic cost: votes are binned into voxels of
// edge bin_size_factor·h (weighted centroids), seeds taken from coarser cells of edge
// seed_cell_factor·h are shifted over the bins within reach in order of decreasing mass, a seed
// that reaches an already converged mode joins it, seeds of a few stray votes join the mode that
// would pull them in (without shifting), the kernel is truncated at kernel_cutoff·h, and the final
// mode positions are refined over the raw votes. Its modes are within 1 mm of MeanShiftExact's
// (tested).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace symfm6d::geometry {

struct MeanShiftOptions {
  double bandwidth = 0.04;         ///< h, metres (the reference's 0.04 m).
  int max_iterations = 300;        ///< Per seed.
  double tolerance_factor = 1e-3;  ///< Stop when the shift is below tolerance_factor·h.
  double bin_size_factor = 0.5;    ///< Vote bins of edge factor·h (MeanShift only).
  double seed_cell_factor = 1.0;   ///< Seed cells of edge factor·h (MeanShift only).
  double kernel_cutoff = 4.0;      ///< Kernel truncated beyond cutoff·h (MeanShift only).
  double merge_factor = 0.5;       ///< Modes closer than factor·h are one mode.
  int max_refined_modes = 8;       ///< Strongest modes refined over the raw votes.
  /// Seeds holding less than this fraction of the votes (stray outliers) are not shifted: such a
  /// seed joins the mode whose kernel-weighted mass at the seed exceeds the seed's own (so that
  /// it would be pulled in), else it is a mode of its own (MeanShift only).
  double light_seed_fraction = 0.01;
  void Check() const;
};

struct MeanShiftMode {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  ///< Same frame and unit as the votes.
  std::vector<int32_t> inliers;  ///< Indices of the votes that converged to this mode, ascending.
  int64_t support() const { return static_cast<int64_t>(inliers.size()); }
};

struct MeanShiftResult {
  std::vector<MeanShiftMode> modes;  ///< Strongest (most inliers) first; empty for no votes.
  int iterations = 0;                ///< Total shift iterations (all seeds).
  bool converged = true;             ///< False when a seed hit max_iterations.
};

/// Fast mean shift. votes: 3×N, finite (throws otherwise). N = 0 gives no modes.
MeanShiftResult MeanShift(const Eigen::Matrix3Xf& votes, const MeanShiftOptions& options = {});

/// The reference algorithm, O(N²) memory-free but O(N²) time per iteration. Returns every mode
/// (greedily: strongest, then the strongest among the votes not yet assigned, ...).
MeanShiftResult MeanShiftExact(const Eigen::Matrix3Xf& votes, const MeanShiftOptions& options = {});

}  // namespace symfm6d::geometry
