// Rigid transforms with the frames in the names.
//
// Convention: `b_from_a` maps coordinates of a point in frame a to its coordinates in frame b,
//   point_in_b = b_from_a * point_in_a,   c_from_a = c_from_b * b_from_a.
// Typical frames: obj (object model), cam (a camera, OpenCV axes: x right, y down, z forward),
// cam0 (the first camera of a multi-view group), world. Translations are in metres unless a
// function says otherwise (BOP files use millimetres).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>

namespace symfm6d::geometry {

/// Tolerance for ‖RᵀR − I‖∞ and |det R − 1| when a rotation comes from a file.
inline constexpr double kRotationTolerance = 1e-4;

/// True when `R` is orthonormal with determinant +1 within `tolerance`, and finite.
bool IsRotationMatrix(const Eigen::Matrix3d& R, double tolerance = kRotationTolerance);

/// The nearest rotation to `M` (SVD projection); throws when M is singular or not finite.
Eigen::Matrix3d ProjectToRotation(const Eigen::Matrix3d& M);

/// The largest deviation from a rotation that a rotation read from a file may have and still be
/// projected onto the nearest rotation. Files store rotations with few digits: LM-O's
/// scene_gt.json has rotations up to 9.6e-3 from orthonormal (det up to 1.0137).
inline constexpr double kStoredRotationTolerance = 0.05;

/// max(‖RᵀR − I‖∞, |det R − 1|); +inf when R is not finite.
double RotationDeviation(const Eigen::Matrix3d& R);

/// What a reader did with the rotations of one file: how many it read, how many it projected
/// (deviation above kRotationTolerance) and the largest deviation among those.
struct RotationRepairs {
  int64_t read = 0;
  int64_t projected = 0;
  double max_deviation = 0;
  void Merge(const RotationRepairs& other);
  /// "939 of 1445 rotations were projected onto the nearest rotation (largest deviation
  /// 9.6e-03)"; empty when none was projected.
  std::string Summary() const;
};

/// A rotation as a file stores it. Within kRotationTolerance it is returned as it is; within
/// kStoredRotationTolerance and with a positive determinant it is projected onto the nearest
/// rotation (SVD) and counted in `repairs` (when given); otherwise (not finite, det <= 0, or
/// farther) throws core::Error starting with `what` and giving the deviation and determinant.
Eigen::Matrix3d RotationFromFile(const Eigen::Matrix3d& R,
                                 const std::string& what,
                                 RotationRepairs* repairs = nullptr);

class Rigid3d {
 public:
  /// The identity.
  Rigid3d() : rotation_(Eigen::Matrix3d::Identity()), translation_(Eigen::Vector3d::Zero()) {}
  /// Throws symfm6d::core::Error when `rotation` is not a rotation (IsRotationMatrix) or any value
  /// is not finite; `what` names the source in that message (for example a file and key).
  Rigid3d(const Eigen::Matrix3d& rotation,
          const Eigen::Vector3d& translation,
          const std::string& what = "Rigid3d");

  /// From the top 3×4 block of a 3×4 or 4×4 matrix [R | t]; checks as the constructor.
  static Rigid3d FromMatrix(const Eigen::MatrixXd& matrix, const std::string& what = "Rigid3d");
  /// Without any check: for rotations computed by trusted code (SVD, Rodrigues).
  static Rigid3d Unchecked(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);
  /// Rotation about `axis` (any length > 0) by `angle_rad`, right-handed, about the line through
  /// `point_on_axis`.
  static Rigid3d AxisAngle(const Eigen::Vector3d& axis,
                           double angle_rad,
                           const Eigen::Vector3d& point_on_axis = Eigen::Vector3d::Zero());

  const Eigen::Matrix3d& rotation() const { return rotation_; }
  const Eigen::Vector3d& translation() const { return translation_; }

  Rigid3d Inverse() const;
  Eigen::Matrix4d ToMatrix4() const;
  Eigen::Matrix<double, 3, 4> ToMatrix3x4() const;

  /// Composition: (c_from_b * b_from_a) = c_from_a.
  Rigid3d operator*(const Rigid3d& b_from_a) const;
  /// point_in_b = b_from_a * point_in_a.
  Eigen::Vector3d operator*(const Eigen::Vector3d& point_in_a) const {
    return rotation_ * point_in_a + translation_;
  }
  /// Transforms the columns of a 3×N matrix.
  Eigen::Matrix3Xd operator*(const Eigen::Matrix3Xd& points_in_a) const;
  Eigen::Matrix3Xf TransformFloat(const Eigen::Matrix3Xf& points_in_a) const;

 private:
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d translation_;
};

/// points ← rotation · points + translation for every column of a 3×N matrix, in place, as
/// fixed-size products: Eigen evaluates `rotation * points` for more than a handful of columns with
/// its general matrix product, 20× slower for a 3×3 times a 3×N.
template <typename Scalar, typename Derived>
void TransformColumnsInPlace(const Eigen::Matrix<Scalar, 3, 3>& rotation,
                             const Eigen::Matrix<Scalar, 3, 1>& translation,
                             Eigen::MatrixBase<Derived>& points) {
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    points.col(i) = rotation * points.col(i) + translation;
  }
}

/// Rotation angle of R_a · R_bᵀ in degrees (BOP `re`), in [0, 180].
double RotationAngleDegrees(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b);

}  // namespace symfm6d::geometry
