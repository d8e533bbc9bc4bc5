#include "symfm6d/eval/pose_error.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/kdtree.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace symfm6d::eval {
namespace {

void CheckModelPoints(const Eigen::Matrix3Xd& model_points, const char* function) {
  SYMFM6D_CHECK(model_points.cols() > 0, function,
                ": model_points is empty (3x0); need >= 1 point");
  SYMFM6D_CHECK(model_points.allFinite(), function, ": model_points (3x", model_points.cols(),
                ") contains NaN or Inf");
}

void CheckPose(const Rigid3d& pose, const char* function, const char* name) {
  SYMFM6D_CHECK_FINITE(pose.rotation(), function, ": ", name, " rotation");
  SYMFM6D_CHECK_FINITE(pose.translation(), function, ": ", name, " translation");
}

void CheckSymmetries(const std::vector<Rigid3d>& sym_transforms, const char* function) {
  SYMFM6D_CHECK(!sym_transforms.empty(), function,
                ": sym_transforms is empty; pass at least the identity");
  for (size_t s = 0; s < sym_transforms.size(); ++s) {
    SYMFM6D_CHECK(
        sym_transforms[s].rotation().allFinite() && sym_transforms[s].translation().allFinite(),
        function, ": sym_transforms[", s, "] contains NaN or Inf");
  }
}

using PointsAdaptor = geometry::PointColumnsAdaptor<double>;
using KdTree = geometry::KdTree3<double>;

constexpr size_t kLeafMaxSize = 10;

// The GT pose with symmetry S applied (formats_metrics.md §2): R_gs = R_g R_S,
// t_gs = R_g t_S + t_g, i.e. cam_from_obj = gt · S.
Rigid3d ComposeGtSymmetry(const Rigid3d& gt, const Rigid3d& sym) {
  return Rigid3d::Unchecked(gt.rotation() * sym.rotation(),
                            gt.rotation() * sym.translation() + gt.translation());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// ADD

double Add(const Eigen::Matrix3Xd& model_points, const Rigid3d& est, const Rigid3d& gt) {
  CheckModelPoints(model_points, "Add");
  CheckPose(est, "Add", "est");
  CheckPose(gt, "Add", "gt");
  // (R_e p + t_e) − (R_g p + t_g) = (R_e − R_g) p + (t_e − t_g).
  const Eigen::Matrix3d dR = est.rotation() - gt.rotation();
  const Eigen::Vector3d dt = est.translation() - gt.translation();
  double sum = 0;
  for (Eigen::Index i = 0; i < model_points.cols(); ++i) {
    sum += (dR * model_points.col(i) + dt).norm();
  }
  return sum / static_cast<double>(model_points.cols());
}

// ---------------------------------------------------------------------------------------------
// ADD-S

struct AddSEvaluator::Impl {
  Eigen::Matrix3Xd points;
  PointsAdaptor adaptor;
  std::unique_ptr<KdTree> tree;
  // The points in the order of the tree's leaves: neighbouring queries walk the same branches.
  std::vector<uint32_t> query_order;

  explicit Impl(const Eigen::Matrix3Xd& model_points) : points(model_points) {
    adaptor.points = &points;
    tree = std::make_unique<KdTree>(3, adaptor,
                                    nanoflann::KDTreeSingleIndexAdaptorParams(kLeafMaxSize));
    query_order = tree->vAcc;
  }
};

AddSEvaluator::AddSEvaluator(const Eigen::Matrix3Xd& model_points) {
  CheckModelPoints(model_points, "AddSEvaluator");
  SYMFM6D_CHECK(
      model_points.cols() <= static_cast<Eigen::Index>(std::numeric_limits<uint32_t>::max()),
      "AddSEvaluator: too many model points: ", model_points.cols());
  impl_ = std::make_unique<Impl>(model_points);
}

AddSEvaluator::~AddSEvaluator() = default;
AddSEvaluator::AddSEvaluator(AddSEvaluator&&) noexcept = default;
AddSEvaluator& AddSEvaluator::operator=(AddSEvaluator&&) noexcept = default;

const Eigen::Matrix3Xd& AddSEvaluator::model_points() const {
  SYMFM6D_CHECK(impl_ != nullptr, "AddSEvaluator: used after move");
  return impl_->points;
}

int AddSEvaluator::num_points() const { return static_cast<int>(model_points().cols()); }

double AddSEvaluator::AddS(const Rigid3d& est, const Rigid3d& gt) const {
  SYMFM6D_CHECK(impl_ != nullptr, "AddSEvaluator::AddS: used after move");
  CheckPose(est, "AddS", "est");
  CheckPose(gt, "AddS", "gt");
  // q_i = R_eᵀ (R_g p_i + t_g − t_e) = (R_eᵀ R_g) p_i + R_eᵀ (t_g − t_e): the GT point in the
  // estimate's object frame, where the tree lives. ‖q_i − p_j‖ = ‖g_i − e_j‖ (R_e orthonormal).
  const Eigen::Matrix3d R = est.rotation().transpose() * gt.rotation();
  const Eigen::Vector3d t = est.rotation().transpose() * (gt.translation() - est.translation());
  const Eigen::Matrix3Xd& points = impl_->points;
  const nanoflann::SearchParams params(32, 0.0f, false);
  double sum = 0;
  for (const uint32_t i : impl_->query_order) {
    const Eigen::Vector3d query = R * points.col(i) + t;
    uint32_t index = 0;
    double squared_distance = 0;
    nanoflann::KNNResultSet<double, uint32_t> result(1);
    result.init(&index, &squared_distance);
    impl_->tree->findNeighbors(result, query.data(), params);
    sum += std::sqrt(squared_distance);
  }
  return sum / static_cast<double>(points.cols());
}

double AddS(const Eigen::Matrix3Xd& model_points, const Rigid3d& est, const Rigid3d& gt) {
  CheckPose(est, "AddS", "est");
  CheckPose(gt, "AddS", "gt");
  return AddSEvaluator(model_points).AddS(est, gt);
}

// ---------------------------------------------------------------------------------------------
// ADD(-S)

std::vector<int> YcbSymmetricClassIds() { return {13, 16, 19, 20, 21}; }

bool AddOrAddS::UsesAddS(int class_id) const {
  return std::find(symmetric_class_ids.begin(), symmetric_class_ids.end(), class_id) !=
         symmetric_class_ids.end();
}

double AddOrAddS::Select(int class_id, double add, double adds) const {
  return UsesAddS(class_id) ? adds : add;
}

double AddOrAddS::Compute(int class_id,
                          const Eigen::Matrix3Xd& model_points,
                          const Rigid3d& est,
                          const Rigid3d& gt) const {
  return UsesAddS(class_id) ? eval::AddS(model_points, est, gt) : Add(model_points, est, gt);
}

double AddOrAddS::Compute(int class_id,
                          const AddSEvaluator& evaluator,
                          const Rigid3d& est,
                          const Rigid3d& gt) const {
  return UsesAddS(class_id) ? evaluator.AddS(est, gt) : Add(evaluator.model_points(), est, gt);
}

// ---------------------------------------------------------------------------------------------
// BOP errors

double Re(const Eigen::Matrix3d& R_est, const Eigen::Matrix3d& R_gt) {
  SYMFM6D_CHECK_FINITE(R_est, "Re: R_est");
  SYMFM6D_CHECK_FINITE(R_gt, "Re: R_gt");
  return geometry::RotationAngleDegrees(R_est, R_gt);
}

double Te(const Eigen::Vector3d& t_est, const Eigen::Vector3d& t_gt) {
  SYMFM6D_CHECK_FINITE(t_est, "Te: t_est");
  SYMFM6D_CHECK_FINITE(t_gt, "Te: t_gt");
  return (t_gt - t_est).norm();
}

double Mssd(const Eigen::Matrix3Xd& model_points,
            const Rigid3d& est,
            const Rigid3d& gt,
            const std::vector<Rigid3d>& sym_transforms) {
  CheckModelPoints(model_points, "Mssd");
  CheckPose(est, "Mssd", "est");
  CheckPose(gt, "Mssd", "gt");
  CheckSymmetries(sym_transforms, "Mssd");
  const Eigen::Matrix3Xd pts_est = est * model_points;
  double best_sq = std::numeric_limits<double>::infinity();
  for (const Rigid3d& sym : sym_transforms) {
    const Rigid3d gt_sym = ComposeGtSymmetry(gt, sym);
    const Eigen::Matrix3d& R = gt_sym.rotation();
    const Eigen::Vector3d& t = gt_sym.translation();
    double max_sq = 0;
    for (Eigen::Index i = 0; i < model_points.cols() && max_sq < best_sq; ++i) {
      max_sq = std::max(max_sq, (pts_est.col(i) - (R * model_points.col(i) + t)).squaredNorm());
    }
    // An early exit leaves max_sq >= best_sq, so it never lowers the minimum.
    best_sq = std::min(best_sq, max_sq);
  }
  return std::sqrt(best_sq);
}

double Mspd(const Eigen::Matrix3Xd& model_points,
            const PinholeCamera& camera,
            const Rigid3d& est,
            const Rigid3d& gt,
            const std::vector<Rigid3d>& sym_transforms) {
  CheckModelPoints(model_points, "Mspd");
  camera.Check("Mspd: camera");
  CheckPose(est, "Mspd", "est");
  CheckPose(gt, "Mspd", "gt");
  CheckSymmetries(sym_transforms, "Mspd");
  const auto project = [&camera](const Eigen::Vector3d& x) -> Eigen::Vector2d {
    return {camera.fx * x.x() / x.z() + camera.cx, camera.fy * x.y() / x.z() + camera.cy};
  };
  const Eigen::Index n = model_points.cols();
  Eigen::Matrix2Xd proj_est(2, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    proj_est.col(i) = project(est * model_points.col(i).eval());
    SYMFM6D_CHECK(proj_est.col(i).allFinite(), "Mspd: model point ", i,
                  " lies in the camera plane z = 0 under est; its projection is not finite");
  }
  double best_sq = std::numeric_limits<double>::infinity();
  for (const Rigid3d& sym : sym_transforms) {
    const Rigid3d gt_sym = ComposeGtSymmetry(gt, sym);
    double max_sq = 0;
    for (Eigen::Index i = 0; i < n && max_sq < best_sq; ++i) {
      const Eigen::Vector2d d = proj_est.col(i) - project(gt_sym * model_points.col(i).eval());
      SYMFM6D_CHECK(d.allFinite(), "Mspd: model point ", i,
                    " lies in the camera plane z = 0 under a symmetric GT pose; its projection is "
                    "not finite");
      max_sq = std::max(max_sq, d.squaredNorm());
    }
    best_sq = std::min(best_sq, max_sq);
  }
  return std::sqrt(best_sq);
}

}  // namespace symfm6d::eval
