// Object keypoints and model information files, as FFB6D / SyMFM6D and BOP expect them.
//
// Keypoints are object-frame points in metres. The reference's files (docs/method.md §7):
//   {name}_8_kps.txt    8 lines "x y z" (metres): the keypoints
//   {name}_corners.txt  8 lines "x y z": the bounding-box corners (centre = their mean)
//   {name}_center.txt   1 line "x y z": the centre (the bounding-box centre)
// BOP's models_info.json (formats_metrics.md §1) is in millimetres.
//
// SIFT-FPS (FFB6D's default: keypoints farthest-point-sampled from SIFT detections on renders of
// the textured model) needs a renderer and lives with it; here is plain FPS on the surface, the
// fallback FFB6D also offers.
#pragma once

#include "symfm6d/geometry/symmetry.h"
#include "symfm6d/mesh/mesh.h"

#include <map>
#include <string>

namespace symfm6d::mesh {

/// Keypoints of one object, metres, object frame.
struct ObjectKeypoints {
  Eigen::Matrix3Xd keypoints;           ///< 3×K.
  Eigen::Vector3d centre;               ///< Bounding-box centre.
  Eigen::Matrix<double, 3, 8> corners;  ///< BoundingBox::Corners() order.
};

/// Farthest-point sampling of `num_keypoints` points among `num_samples` uniform surface samples
/// (SampleSurface with `seed`), started from the sample farthest from the centroid
/// (geometry::FarthestPointSample); the centre and corners come from the bounding box.
/// Deterministic for a given seed.
ObjectKeypoints FpsKeypoints(const Mesh& mesh,
                             int num_keypoints = 8,
                             int num_samples = 10000,
                             uint64_t seed = 0);

/// Writes `{folder}/{name}_8_kps.txt` (K lines; the reference's name assumes K = 8, and K is
/// used in the name as "{name}_{K}_kps.txt"), `{folder}/{name}_corners.txt` and
/// `{folder}/{name}_center.txt`, each "x y z" per line in metres, atomically. Creates `folder`.
void WriteKeypointFiles(const std::string& folder,
                        const std::string& name,
                        const ObjectKeypoints& keypoints);

/// Reads a file of "x y z" lines (metres) into 3×N; throws naming the file and line on a
/// malformed line or an empty file.
Eigen::Matrix3Xd ReadPointsTxt(const std::string& path);

/// The models_info.json record of a mesh: diameter, bounding box (min, size) in mm, and
/// `symmetry` (metres, as in geometry::BopModelInfo).
geometry::BopModelInfo ComputeBopModelInfo(const Mesh& mesh,
                                           const geometry::ObjectSymmetry& symmetry = {});

/// BOP models_info.json text: "obj_id" → {diameter, min_x, min_y, min_z, size_x, size_y, size_z
/// (mm), symmetries_discrete (16 numbers, row-major, translation in mm), symmetries_continuous
/// ({axis, offset mm})}; empty symmetry lists are omitted, as BOP does. Readable by
/// geometry::ParseBopModelsInfo.
std::string BopModelsInfoJson(const std::map<int, geometry::BopModelInfo>& models);

/// Writes BopModelsInfoJson atomically to `path`.
void WriteBopModelsInfo(const std::string& path,
                        const std::map<int, geometry::BopModelInfo>& models);

}  // namespace symfm6d::mesh
