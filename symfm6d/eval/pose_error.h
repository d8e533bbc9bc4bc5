// Pose errors of one object instance: ADD, ADD-S (KD-tree), ADD(-S) selection, and the BOP errors
// re, te, MSSD and MSPD (formats_metrics.md §3).
//
// Frames and units. Model points are a 3×N matrix of object-frame points, one point per column, in
// the unit of the data set (metres for YCB-Video, millimetres for BOP). Poses are cam_from_obj
// (estimate and ground truth); their translations share that unit, and every 3-D error is
// returned in it. MSPD is in pixels.
//
// Direction. ADD-S (BOP "adi") runs from each ground-truth point to its nearest estimated point,
// so AddS(est, gt) != AddS(gt, est) in general. Symmetries in MSSD and MSPD are applied to the
// ground truth: R_gs = R_g·R_S, t_gs = R_g·t_S + t_g.
//
// Bad input (an empty point set, a non-finite point, pose, camera or symmetry transform, an empty
// symmetry list) throws symfm6d::core::Error with a message that names the function and the value.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace symfm6d::eval {

using geometry::PinholeCamera;
using geometry::Rigid3d;

/// ADD: mean_i ‖(R_e p_i + t_e) − (R_g p_i + t_g)‖ over the N model points.
/// `model_points`: 3×N, object frame, N >= 1. `est`, `gt`: cam_from_obj. Result in the points'
/// unit.
double Add(const Eigen::Matrix3Xd& model_points, const Rigid3d& est, const Rigid3d& gt);

/// ADD-S (BOP "adi", YCB-Video toolbox "distances_sys"): mean over the ground-truth points
/// g_i = R_g p_i + t_g of min_j ‖g_i − (R_e p_j + t_e)‖, computed with a KD-tree.
///
/// The tree is built once over the object-frame points and reused for every pose pair: since
/// min_j ‖g_i − (R_e p_j + t_e)‖ = min_j ‖R_eᵀ(g_i − t_e) − p_j‖, each query is the ground-truth
/// point mapped into the estimate's object frame. Exact nearest neighbours (no approximation).
/// Thread-safe for concurrent AddS calls on one evaluator. Movable, not copyable.
class AddSEvaluator {
 public:
  /// `model_points`: 3×N object-frame points, N >= 1, all finite. The points are copied.
  explicit AddSEvaluator(const Eigen::Matrix3Xd& model_points);
  ~AddSEvaluator();
  AddSEvaluator(AddSEvaluator&&) noexcept;
  AddSEvaluator& operator=(AddSEvaluator&&) noexcept;
  AddSEvaluator(const AddSEvaluator&) = delete;
  AddSEvaluator& operator=(const AddSEvaluator&) = delete;

  /// ADD-S of estimate `est` against ground truth `gt` (both cam_from_obj), GT→est, in the
  /// points' unit.
  double AddS(const Rigid3d& est, const Rigid3d& gt) const;

  /// The object-frame model points (3×N) the tree was built from.
  const Eigen::Matrix3Xd& model_points() const;
  /// N.
  int num_points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// ADD-S in one call: builds an AddSEvaluator over `model_points` (3×N, object frame) and
/// evaluates it once. Prefer AddSEvaluator when one model is evaluated against many poses.
double AddS(const Eigen::Matrix3Xd& model_points, const Rigid3d& est, const Rigid3d& gt);

/// The 1-based YCB-Video class ids evaluated with ADD-S under ADD(-S) (PoseCNN, PVN3D, FFB6D
/// `ycb_sym_cls_ids`): {13, 16, 19, 20, 21} = 024_bowl, 036_wood_block, 051_large_clamp,
/// 052_extra_large_clamp, 061_foam_brick.
std::vector<int> YcbSymmetricClassIds();

/// ADD(-S) selection: ADD-S for the classes in `symmetric_class_ids`, ADD for all others.
struct AddOrAddS {
  /// Class ids evaluated with ADD-S.
  std::vector<int> symmetric_class_ids = YcbSymmetricClassIds();

  /// True when `class_id` is in symmetric_class_ids.
  bool UsesAddS(int class_id) const;
  /// `adds` when UsesAddS(class_id), else `add` (both in the same unit).
  double Select(int class_id, double add, double adds) const;
  /// The ADD(-S) error of one instance: computes only the error the class needs.
  /// `model_points`: 3×N object frame; poses cam_from_obj.
  double Compute(int class_id,
                 const Eigen::Matrix3Xd& model_points,
                 const Rigid3d& est,
                 const Rigid3d& gt) const;
  /// As Compute, with a prebuilt evaluator of the class's model (used when ADD-S is selected).
  double Compute(int class_id,
                 const AddSEvaluator& evaluator,
                 const Rigid3d& est,
                 const Rigid3d& gt) const;
};

/// BOP re: the rotation error in degrees, acos(clip((trace(R_e R_gᵀ) − 1)/2, −1, 1)), in
/// [0, 180]. Both inputs are 3×3 rotations (checked finite).
double Re(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt);

/// BOP te: ‖t_gt − t_est‖ in the translations' unit.
double Te(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt);

/// BOP MSSD: min over S in `sym_transforms` of max_i ‖e_i − (R_g R_S p_i + R_g t_S + t_g)‖, with
/// e_i = R_e p_i + t_e. `model_points`: 3×N object frame; poses cam_from_obj; `sym_transforms`:
/// obj_from_obj symmetries (for example geometry::SymmetryTransformsBop), non-empty, normally
/// starting with the identity. Result in the points' unit. No diameter shortcut (BOP's
/// eval_calc_errors returns inf when ‖t_e − t_g‖ >= diameter; that is the caller's choice).
double Mssd(const Eigen::Matrix3Xd& model_points,
            const Rigid3d& est,
            const Rigid3d& gt,
            const std::vector<Rigid3d>& sym_transforms);

/// BOP MSPD: as Mssd on the pixel projections, min over S of max_i ‖π(e_i) − π(g_i^S)‖ with
/// π(x) = (fx·x/z + cx, fy·y/z + cy) of `camera` (pixels). As in bop_toolkit's project_pts there
/// is no clipping and no distortion: points must lie in front of the camera for a meaningful
/// value. BOP scores compare error·640/image_width against its pixel thresholds.
double Mspd(const Eigen::Matrix3Xd& model_points,
            const PinholeCamera& camera,
            const Rigid3d& est,
            const Rigid3d& gt,
            const std::vector<Rigid3d>& sym_transforms);

}  // namespace symfm6d::eval
