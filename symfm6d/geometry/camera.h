// Pinhole cameras (OpenCV axes: x right, y down, z forward; pixel (u, v) = (column, row)).
#pragma once

#include <Eigen/Core>

#include <string>

namespace symfm6d::geometry {

struct PinholeCamera {
  double fx = 0, fy = 0;  ///< Focal lengths in pixels.
  double cx = 0, cy = 0;  ///< Principal point in pixels.
  int width = 0, height = 0;

  /// Throws when a focal length is not positive or a value is not finite, naming `what`.
  void Check(const std::string& what = "PinholeCamera") const;

  /// From a row-major 3×3 K (BOP cam_K); checks that the matrix is a pinhole K.
  static PinholeCamera FromMatrix(const Eigen::Matrix3d& K,
                                  int width,
                                  int height,
                                  const std::string& what = "K");
  Eigen::Matrix3d K() const;

  /// Pixel of a point in the camera frame: u = fx·x/z + cx, v = fy·y/z + cy. Requires z > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const;
  /// The point at depth z (same unit as the result) seen at integer pixel (u, v), without the
  /// +0.5 pixel-centre shift, as the references do: X = (u − cx)·z/fx, Y = (v − cy)·z/fy.
  Eigen::Vector3d BackProject(int u, int v, double z) const;

  /// A camera for an image scaled by `factor` (for example 0.5 for half resolution).
  PinholeCamera Scaled(double factor) const;
};

/// YCB-Video's two colour cameras (formats_metrics.md §4): K1 for data_syn and videos < 60,
/// K2 for videos >= 60. 640×480.
PinholeCamera YcbCameraK1();
PinholeCamera YcbCameraK2();
/// The camera of YCB-Video video `video_id` (0..91).
PinholeCamera YcbCameraForVideo(int video_id);
/// The camera of a YCB-Video list item such as "data/0048/000001" or "data_syn/000123".
PinholeCamera YcbCameraForItem(const std::string& item);

}  // namespace symfm6d::geometry
