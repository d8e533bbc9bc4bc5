#include "symfm6d/render/rig.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <random>

namespace symfm6d::render {
namespace {

constexpr double kDegree = M_PI / 180.0;

Eigen::Vector3d Spherical(double distance, double azimuth_deg, double elevation_deg) {
  const double az = azimuth_deg * kDegree, el = elevation_deg * kDegree;
  return distance *
         Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

}  // namespace

RigType ParseRigType(const std::string& name, const std::string& key) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower == "fixcam") return RigType::kFixCam;
  if (lower == "wigglecam") return RigType::kWiggleCam;
  if (lower == "symmovcam") return RigType::kSymMovCam;
  SYMFM6D_THROW(key, ": unknown camera rig '", name, "' (expected fixcam, wigglecam or symmovcam)");
}

std::string RigTypeName(RigType type) {
  switch (type) {
    case RigType::kFixCam:
      return "fixcam";
    case RigType::kWiggleCam:
      return "wigglecam";
    case RigType::kSymMovCam:
      return "symmovcam";
  }
  return "unknown";
}

void RigOptions::Check() const {
  SYMFM6D_CHECK(distance_m > 0, "distance_m must be positive, got ", distance_m);
  SYMFM6D_CHECK(elevation_deg > -90 && elevation_deg < 90,
                "elevation_deg must be in (-90, 90), got ", elevation_deg);
  SYMFM6D_CHECK(wiggle_position_m >= 0 && wiggle_rotation_deg >= 0,
                "wiggle_position_m and wiggle_rotation_deg must be >= 0");
  SYMFM6D_CHECK(min_distance_m > 0 && max_distance_m >= min_distance_m,
                "min_distance_m/max_distance_m must satisfy 0 < min <= max, got ", min_distance_m,
                ", ", max_distance_m);
  SYMFM6D_CHECK(
      min_elevation_deg > -90 && max_elevation_deg < 90 && min_elevation_deg <= max_elevation_deg,
      "min_elevation_deg/max_elevation_deg must satisfy -90 < min <= max < 90, got ",
      min_elevation_deg, ", ", max_elevation_deg);
  SYMFM6D_CHECK(target_jitter_m >= 0, "target_jitter_m must be >= 0");
  SYMFM6D_CHECK(min_height_m >= 0, "min_height_m must be >= 0");
  // The lowest camera centre the options allow must be above the table.
  if (type == RigType::kSymMovCam) {
    const double sine = std::sin(min_elevation_deg * kDegree);
    const double lowest = std::min(min_distance_m * sine, max_distance_m * sine);
    SYMFM6D_CHECK(lowest >= min_height_m, "min_elevation_deg/min_distance_m: a symmovcam camera ",
                  "centre can be ", lowest,
                  " m above the table top, i.e. inside or below the "
                  "table (min_height_m = ",
                  min_height_m, ")");
  } else {
    const double lowest = distance_m * std::sin(elevation_deg * kDegree) -
                          (type == RigType::kWiggleCam ? wiggle_position_m : 0.0);
    SYMFM6D_CHECK(lowest >= min_height_m, "elevation_deg/distance_m: a ", RigTypeName(type),
                  " camera centre is ", lowest,
                  " m above the table top, i.e. inside or below "
                  "the table (min_height_m = ",
                  min_height_m, ")");
  }
}

geometry::Rigid3d LookAt(const Eigen::Vector3d& eye,
                         const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up) {
  const Eigen::Vector3d forward = target - eye;
  SYMFM6D_CHECK(forward.norm() > 1e-9, "LookAt: the eye equals the target");
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d x_raw = z.cross(up);
  SYMFM6D_CHECK(x_raw.norm() > 1e-9, "LookAt: the view direction is parallel to up");
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  const Eigen::Matrix3d rotation = world_from_cam.transpose();
  return geometry::Rigid3d::Unchecked(rotation, -rotation * eye);
}

void CheckCameraAboveTable(const geometry::Rigid3d& cam_from_world,
                           double min_height_m,
                           const std::string& key) {
  const Eigen::Vector3d centre = cam_from_world.Inverse().translation();
  SYMFM6D_CHECK(centre.z() >= min_height_m, key, ": camera centre at (", centre.x(), ", ",
                centre.y(), ", ", centre.z(),
                ") m is inside or below the table (it must be at least ", min_height_m,
                " m above the table top z = 0)");
}

std::vector<RigCamera> MakeRig(const RigOptions& options, uint64_t seed) {
  options.Check();
  core::Rng rng(core::DeriveSeed(seed, 0x516));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<RigCamera> cameras;
  if (options.type == RigType::kSymMovCam) {
    for (int quadrant = 0; quadrant < 4; ++quadrant) {
      const double azimuth = 90.0 * (quadrant + unit(rng));
      const double elevation = options.min_elevation_deg +
                               (options.max_elevation_deg - options.min_elevation_deg) * unit(rng);
      const double distance =
          options.min_distance_m + (options.max_distance_m - options.min_distance_m) * unit(rng);
      const Eigen::Vector3d target((2 * unit(rng) - 1) * options.target_jitter_m,
                                   (2 * unit(rng) - 1) * options.target_jitter_m, 0.0);
      const geometry::Rigid3d pose =
          LookAt(target + Spherical(distance, azimuth, elevation), target);
      CheckCameraAboveTable(
          pose, options.min_height_m,
          "min_elevation_deg/min_distance_m (symmovcam camera " + std::to_string(quadrant) + ")");
      cameras.push_back({pose, pose});
    }
    return cameras;
  }
  for (int k = 0; k < 3; ++k) {
    const double azimuth = options.azimuth0_deg + 120.0 * k;
    const geometry::Rigid3d nominal = LookAt(
        Spherical(options.distance_m, azimuth, options.elevation_deg), Eigen::Vector3d::Zero());
    CheckCameraAboveTable(nominal, options.min_height_m,
                          "elevation_deg/distance_m (" + RigTypeName(options.type) + " camera " +
                              std::to_string(k) + ")");
    RigCamera camera{nominal, nominal};
    if (options.type == RigType::kWiggleCam) {
      // Jitter the camera in its world pose: world_from_cam' = (R_j·R, c + δ).
      const geometry::Rigid3d world_from_cam = nominal.Inverse();
      const Eigen::Vector3d delta((2 * unit(rng) - 1) * options.wiggle_position_m,
                                  (2 * unit(rng) - 1) * options.wiggle_position_m,
                                  (2 * unit(rng) - 1) * options.wiggle_position_m);
      Eigen::Vector3d axis(2 * unit(rng) - 1, 2 * unit(rng) - 1, 2 * unit(rng) - 1);
      if (axis.norm() < 1e-6) axis = Eigen::Vector3d::UnitZ();
      const double angle = options.wiggle_rotation_deg * kDegree * unit(rng);
      const Eigen::Matrix3d jitter = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
      const geometry::Rigid3d jittered = geometry::Rigid3d::Unchecked(
          jitter * world_from_cam.rotation(), world_from_cam.translation() + delta);
      camera.cam_from_world = jittered.Inverse();
      CheckCameraAboveTable(
          camera.cam_from_world, options.min_height_m,
          "elevation_deg/wiggle_position_m (wigglecam camera " + std::to_string(k) + ")");
    }
    cameras.push_back(camera);
  }
  return cameras;
}

}  // namespace symfm6d::render
