#include "symfm6d/geometry/rigid3.h"

#include "symfm6d/core/check.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace symfm6d::geometry {

bool IsRotationMatrix(const Eigen::Matrix3d& R, double tolerance) {
  if (!R.allFinite()) return false;
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return ortho <= tolerance && std::abs(R.determinant() - 1.0) <= tolerance;
}

Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& M) {
  SYMFM6D_CHECK_FINITE(M, "ProjectToRotation: matrix");
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  SYMFM6D_CHECK(svd.singularValues()(2) > 1e-12 * std::max(1.0, svd.singularValues()(0)),
                "ProjectToRotation: matrix is singular");
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(2) *= -1;
  return U * V.transpose();
}

double RotationDeviation(const Eigen::Matrix3d& R) {
  if (!R.allFinite()) return std::numeric_limits<double>::infinity();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return std::max(ortho, std::abs(R.determinant() - 1.0));
}

void RotationRepairs::Merge(const RotationRepairs& other) {
  read += other.read;
  projected += other.projected;
  max_deviation = std::max(max_deviation, other.max_deviation);
}

std::string RotationRepairs::Summary() const {
  if (projected == 0) return "";
  char text[160];
  std::snprintf(text, sizeof(text),
                "%lld of %lld rotations were projected onto the nearest rotation (largest "
                "deviation %.1e)",
                static_cast<long long>(projected), static_cast<long long>(read), max_deviation);
  return text;
}

Eigen::Matrix3d RotationFromFile(const Eigen::Matrix3d& R,
                                 const std::string& what,
                                 RotationRepairs* repairs) {
  SYMFM6D_CHECK(R.allFinite(), what, ": rotation has a value that is not finite");
  const double deviation = RotationDeviation(R);
  const double det = R.determinant();
  if (repairs != nullptr) ++repairs->read;
  if (deviation <= kRotationTolerance) return R;
  SYMFM6D_CHECK(det > 0 && deviation <= kStoredRotationTolerance, what,
                ": not a rotation (max(|RᵀR - I|, |det - 1|) = ", deviation, ", det = ", det,
                "); rounded rotations are projected up to ", kStoredRotationTolerance);
  if (repairs != nullptr) {
    ++repairs->projected;
    repairs->max_deviation = std::max(repairs->max_deviation, deviation);
  }
  return ProjectToRotation(R);
}

Rigid3d::Rigid3d(const Eigen::Matrix3d& rotation,
                 const Eigen::Vector3d& translation,
                 const std::string& what)
    : rotation_(rotation), translation_(translation) {
  SYMFM6D_CHECK_FINITE(rotation, what, ": rotation");
  SYMFM6D_CHECK_FINITE(translation, what, ": translation");
  if (!IsRotationMatrix(rotation)) {
    const double ortho =
        (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    SYMFM6D_THROW(what, ": rotation is not orthonormal with det +1 (max |RᵀR - I| = ", ortho,
                  ", det = ", rotation.determinant(), ")");
  }
}

Rigid3d Rigid3d::FromMatrix(const Eigen::MatrixXd& matrix, const std::string& what) {
  SYMFM6D_CHECK(matrix.rows() >= 3 && matrix.cols() == 4, what,
                ": expected a 3x4 or 4x4 matrix, got ", matrix.rows(), "x", matrix.cols());
  return Rigid3d(matrix.block<3, 3>(0, 0), matrix.block<3, 1>(0, 3), what);
}

Rigid3d Rigid3d::Unchecked(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  Rigid3d out;
  out.rotation_ = rotation;
  out.translation_ = translation;
  return out;
}

Rigid3d Rigid3d::AxisAngle(const Eigen::Vector3d& axis,
                           double angle_rad,
                           const Eigen::Vector3d& point_on_axis) {
  SYMFM6D_CHECK(axis.allFinite() && axis.norm() > 1e-12,
                "AxisAngle: axis must be finite and non-zero");
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  return Unchecked(R, point_on_axis - R * point_on_axis);
}

Rigid3d Rigid3d::Inverse() const {
  const Eigen::Matrix3d Rt = rotation_.transpose();
  return Unchecked(Rt, -(Rt * translation_));
}

Eigen::Matrix4d Rigid3d::ToMatrix4() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = rotation_;
  m.block<3, 1>(0, 3) = translation_;
  return m;
}

Eigen::Matrix<double, 3, 4> Rigid3d::ToMatrix3x4() const {
  Eigen::Matrix<double, 3, 4> m;
  m << rotation_, translation_;
  return m;
}

Rigid3d Rigid3d::operator*(const Rigid3d& b_from_a) const {
  return Unchecked(rotation_ * b_from_a.rotation_,
                   rotation_ * b_from_a.translation_ + translation_);
}

Eigen::Matrix3Xd Rigid3d::operator*(const Eigen::Matrix3Xd& points_in_a) const {
  Eigen::Matrix3Xd points_in_b = points_in_a;
  TransformColumnsInPlace(rotation_, translation_, points_in_b);
  return points_in_b;
}

Eigen::Matrix3Xf Rigid3d::TransformFloat(const Eigen::Matrix3Xf& points_in_a) const {
  Eigen::Matrix3Xf points_in_b = points_in_a;
  TransformColumnsInPlace(Eigen::Matrix3f(rotation_.cast<float>()),
                          Eigen::Vector3f(translation_.cast<float>()), points_in_b);
  return points_in_b;
}

double RotationAngleDegrees(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const double c = std::clamp(0.5 * ((R_a * R_b.transpose()).trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

}  // namespace symfm6d::geometry
