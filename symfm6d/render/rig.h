// Camera rigs around the table (world frame of scene.h: metres, z up, table top z = 0).
//
//   FixCam     3 cameras at fixed azimuths (azimuth0 + 0°, 120°, 240°), one elevation and distance,
//              all looking at the table centre; exact annotated poses.
//   WiggleCam  the FixCam poses with a random jitter per scene (position uniform in
//              ±wiggle_position_m per axis, rotation about a random axis up to
//              wiggle_rotation_deg): the images are rendered from the jittered (true) poses, while
//              the annotated poses are the nominal FixCam ones, i.e. deliberately inaccurate.
//   SymMovCam  4 cameras at new positions every scene, one per quadrant of azimuth
//              ([0°, 90°), [90°, 180°), ...), distance and elevation drawn from ranges, looking at
//              a point near the table centre; exact annotated poses.
// A camera whose centre is below min_height_m above the table top (inside or under the table)
// is an error naming the key that put it there.
#pragma once

#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/render/scene.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::render {

enum class RigType { kFixCam, kWiggleCam, kSymMovCam };

/// "fixcam", "wigglecam", "symmovcam" (case-insensitive); throws naming `key` otherwise.
RigType ParseRigType(const std::string& name, const std::string& key = "--rig");
std::string RigTypeName(RigType type);

struct RigOptions {
  RigType type = RigType::kFixCam;
  // FixCam / WiggleCam.
  double distance_m = 0.9;    ///< Key `distance_m`: from the look-at point.
  double elevation_deg = 40;  ///< Key `elevation_deg`: above the table plane.
  double azimuth0_deg = -90;  ///< Azimuth of camera 0 (from +x towards +y).
  double wiggle_position_m = 0.03;
  double wiggle_rotation_deg = 3.0;
  // SymMovCam.
  double min_distance_m = 0.7;  ///< Key `min_distance_m`.
  double max_distance_m = 1.1;
  double min_elevation_deg = 25;  ///< Key `min_elevation_deg`.
  double max_elevation_deg = 65;
  double target_jitter_m = 0.05;  ///< Look-at point drawn in ±this around the table centre (xy).
  /// Every camera centre must be at least this high above the table top, metres.
  double min_height_m = 0.05;
  /// Throws core::Error naming the key of a value out of range.
  void Check() const;
};

/// One camera of a rig for one scene.
struct RigCamera {
  geometry::Rigid3d cam_from_world;            ///< The true pose: what the image shows.
  geometry::Rigid3d annotated_cam_from_world;  ///< The pose the dataset annotates.
};

/// cam_from_world of a camera at `eye` looking at `target` (OpenCV axes: z towards the target,
/// x right, y down with `up` pointing up in the image). Throws when eye == target or the view
/// direction is parallel to `up`.
geometry::Rigid3d LookAt(const Eigen::Vector3d& eye,
                         const Eigen::Vector3d& target,
                         const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

/// Throws core::Error naming `key` when the camera centre lies inside or below the table (less
/// than `min_height_m` above z = 0).
void CheckCameraAboveTable(const geometry::Rigid3d& cam_from_world,
                           double min_height_m,
                           const std::string& key);

/// The cameras of one scene (3 for FixCam/WiggleCam, 4 for SymMovCam). Deterministic for a
/// given seed (FixCam ignores it).
std::vector<RigCamera> MakeRig(const RigOptions& options, uint64_t seed);

}  // namespace symfm6d::render
