// Symmetry discovery on a mesh, as SyMFM6D describes it (utils/find_symmetries.py,
// docs/method.md §3): from an initial axis, optimise the axis (and a point on it) with Adam on the
// ADD-S between the surface and its copy rotated by a set of test angles; the test angles decide
// the hypothesis: continuous (angles that are multiples of no small order) or discrete of order n
// (k·360°/n). Only proper rotations are searched, so a mirror symmetry that equals a rotation
// (for example a box's mirror planes composed in pairs) is found as that rotation and any other
// reflection is ignored, as the reference does for YCB.
//
// Differences from the reference, each deliberate: the ADD-S runs from a few hundred surface
// samples (the queries) to a dense sample of the surface (the targets), so that a true symmetry
// scores about one target spacing and the decision threshold is relative to that spacing; the
// learning rate decays exponentially (to 5 % over the run) so the axis settles well below 1°;
// and, when the mesh is textured, a hypothesis must also map the texture onto itself, so a
// printed label breaks a can's geometric symmetry as it does for YCB-Video's ADD(-S) protocol.
//
// Frames and units: object frame, metres; axes are unit vectors, offsets points on the axis.
#pragma once

#include "symfm6d/geometry/symmetry.h"
#include "symfm6d/mesh/mesh.h"

#include <memory>
#include <vector>

namespace symfm6d::mesh {

struct SymmetryDiscoveryOptions {
  int num_targets = 10000;  ///< Dense surface samples that the rotated queries are matched to.
  int num_queries = 400;    ///< Surface samples rotated by each hypothesis.
  int max_order = 8;        ///< Discrete orders tested: max_order down to 2.
  /// Test angles of a continuous hypothesis (degrees): multiples of no order <= 8.
  std::vector<double> continuous_angles_deg = {23, 67, 111, 157, 199, 241, 293, 331};
  int iterations = 80;          ///< Adam iterations of one refinement.
  int refine_queries = 150;     ///< Queries used by the refinement's gradient steps.
  double learning_rate = 0.01;  ///< Adam step, in units of the mesh diameter (and radians).
  bool optimise_centre = true;  ///< Also optimise the point on the axis.
  /// Accept a hypothesis when its mean distance is below accept_spacings · target spacing
  /// (target spacing = 0.5·sqrt(area / num_targets), the mean distance of a random surface point
  /// to the nearest target, which is what an exact symmetry scores) and under 1 % of the rotated
  /// queries lie farther than 4 spacings from the surface.
  double accept_spacings = 1.4;
  bool use_texture = true;        ///< Require the texture to match too (textured meshes only).
  double max_colour_miss = 0.05;  ///< Largest accepted fraction of queries whose colour differs.
  uint64_t seed = 0;

  void Check() const;
};

/// One tested axis.
struct AxisHypothesis {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   ///< Unit, object frame.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< A point on the axis, metres.
  int order = 0;           ///< 0: continuous; n >= 2: discrete of order n.
  double error = 0;        ///< Mean query-to-surface distance over the test angles, metres.
  double colour_miss = 0;  ///< Fraction of queries whose colour does not match (0 untextured).
  double outliers = 0;     ///< Fraction of rotated queries farther than 4 spacings.
  bool geometric = false;  ///< error (and outliers) within the options' thresholds.
  bool accepted = false;   ///< geometric, and colour_miss within its threshold.
};

class SymmetryDiscovery {
 public:
  /// Samples the surface of `mesh` (checked; positive area) once.
  explicit SymmetryDiscovery(const Mesh& mesh, const SymmetryDiscoveryOptions& options = {});
  ~SymmetryDiscovery();
  SymmetryDiscovery(const SymmetryDiscovery&) = delete;
  SymmetryDiscovery& operator=(const SymmetryDiscovery&) = delete;

  /// Scores the hypothesis (axis through offset, order; 0 = continuous) without optimising.
  AxisHypothesis Evaluate(const Eigen::Vector3d& axis,
                          const Eigen::Vector3d& offset,
                          int order) const;
  /// Optimises the axis (and offset) of a hypothesis of `order` from the given start with Adam;
  /// returns the best iterate, scored.
  AxisHypothesis Refine(const Eigen::Vector3d& axis,
                        const Eigen::Vector3d& offset,
                        int order) const;
  /// Decides the order of an axis from a prior: tries continuous, then n = max_order..2, each
  /// refined from the prior when `refine`; returns the first accepted hypothesis, or the best
  /// rejected one (accepted = false).
  AxisHypothesis ClassifyAxis(const Eigen::Vector3d& axis,
                              const Eigen::Vector3d& offset,
                              bool refine = true) const;
  /// Searches candidate axes through the bounding-box centre (principal axes of the surface,
  /// the box axes, and their pairwise bisectors), refining the promising ones, and returns the
  /// symmetry in BOP form: the continuous axes, and the discrete rotations not generated by them
  /// (for discrete-only objects the whole group, closed under composition, identity excluded).
  geometry::ObjectSymmetry Discover() const;

  /// Target spacing, metres (see SymmetryDiscoveryOptions::accept_spacings).
  double spacing() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// SymmetryDiscovery(mesh, options).Discover().
geometry::ObjectSymmetry DiscoverSymmetries(const Mesh& mesh,
                                            const SymmetryDiscoveryOptions& options = {});

}  // namespace symfm6d::mesh
