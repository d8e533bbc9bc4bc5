#include "symfm6d/geometry/camera.h"

#include "symfm6d/core/check.h"

#include <cmath>

namespace symfm6d::geometry {

void PinholeCamera::Check(const std::string& what) const {
  SYMFM6D_CHECK(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy),
                what, ": intrinsics must be finite");
  SYMFM6D_CHECK(fx > 0 && fy > 0, what, ": focal lengths must be positive, got fx=", fx,
                " fy=", fy);
  SYMFM6D_CHECK(width >= 0 && height >= 0, what, ": image size must be >= 0, got ", width, "x",
                height);
}

PinholeCamera PinholeCamera::FromMatrix(const Eigen::Matrix3d& K,
                                        int width,
                                        int height,
                                        const std::string& what) {
  SYMFM6D_CHECK_FINITE(K, what);
  SYMFM6D_CHECK(std::abs(K(1, 0)) < 1e-9 && std::abs(K(2, 0)) < 1e-9 && std::abs(K(2, 1)) < 1e-9 &&
                    std::abs(K(2, 2) - 1.0) < 1e-9,
                what, ": not a pinhole matrix [[fx 0 cx] [0 fy cy] [0 0 1]]");
  SYMFM6D_CHECK(std::abs(K(0, 1)) < 1e-9, what, ": skew is not supported (K[0][1] = ", K(0, 1),
                ")");
  PinholeCamera camera{K(0, 0), K(1, 1), K(0, 2), K(1, 2), width, height};
  camera.Check(what);
  return camera;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& point_in_cam) const {
  return {fx * point_in_cam.x() / point_in_cam.z() + cx,
          fy * point_in_cam.y() / point_in_cam.z() + cy};
}

Eigen::Vector3d PinholeCamera::BackProject(int u, int v, double z) const {
  return {(u - cx) * z / fx, (v - cy) * z / fy, z};
}

PinholeCamera PinholeCamera::Scaled(double factor) const {
  SYMFM6D_CHECK(factor > 0 && std::isfinite(factor), "PinholeCamera::Scaled: factor must be > 0");
  return {fx * factor,
          fy * factor,
          cx * factor,
          cy * factor,
          static_cast<int>(std::lround(width * factor)),
          static_cast<int>(std::lround(height * factor))};
}

PinholeCamera YcbCameraK1() { return {1066.778, 1067.487, 312.9869, 241.3109, 640, 480}; }
PinholeCamera YcbCameraK2() { return {1077.836, 1078.189, 323.7872, 279.6921, 640, 480}; }

PinholeCamera YcbCameraForVideo(int video_id) {
  SYMFM6D_CHECK(video_id >= 0 && video_id <= 91, "YCB-Video video id must be in [0, 91], got ",
                video_id);
  return video_id >= 60 ? YcbCameraK2() : YcbCameraK1();
}

PinholeCamera YcbCameraForItem(const std::string& item) {
  if (item.rfind("data_syn", 0) == 0) return YcbCameraK1();
  // "data/XXXX/YYYYYY": the reference reads int(item[5:9]).
  SYMFM6D_CHECK(item.size() >= 9 && item.rfind("data/", 0) == 0, "YCB-Video item '", item,
                "' is neither data_syn/NNNNNN nor data/XXXX/YYYYYY");
  int video = 0;
  for (int i = 5; i < 9; ++i) {
    SYMFM6D_CHECK(item[i] >= '0' && item[i] <= '9', "YCB-Video item '", item,
                  "' has no 4-digit video number");
    video = 10 * video + (item[i] - '0');
  }
  return YcbCameraForVideo(video);
}

}  // namespace symfm6d::geometry
