// Preparing a set of object models for training: the library side of "one command writes the
// keypoints for any mesh folder". Reads a folder of meshes and writes, for each object, the BOP
// model and models_info.json record and the reference's keypoint files.
#pragma once

#include "symfm6d/geometry/symmetry.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh.h"
#include "symfm6d/mesh/symmetry_discovery.h"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace symfm6d::mesh {

/// One object of a model set.
struct ModelEntry {
  int id = 0;                         ///< Object id (BOP obj_id), >= 1, unique in a set.
  std::string name;                   ///< Object name: file names of the keypoint files.
  Mesh mesh;                          ///< Metres, object frame.
  geometry::ObjectSymmetry symmetry;  ///< Known symmetry; empty when unknown or none.
};

/// Reads every `.ply`, `.obj`, `.off` and `.stl` file of `folder` (not recursive), sorted by file
/// name. The id is the number of a BOP name `obj_NNNNNN`, otherwise the 1-based position; the
/// name is the file stem. Coordinates are multiplied by `unit_scale` (0.001 for BOP models). Throws
/// naming the folder when it does not exist or holds no mesh, naming the file when one fails to
/// load, and on duplicate ids.
std::vector<ModelEntry> ReadModelFolder(const std::string& folder, double unit_scale = 1.0);

struct ModelSetOptions {
  int num_keypoints = 8;  ///< FPS keypoints per object (the reference uses 8).
  /// When set, computes each object's keypoints instead of FPS on the surface (for example
  /// render::SiftFpsKeypoints, which needs the renderer above this layer).
  std::function<ObjectKeypoints(const ModelEntry&)> keypoints;
  int num_samples = 10000;  ///< Surface samples the keypoints are chosen from.
  uint64_t seed = 0;
  /// Run symmetry discovery for entries whose symmetry is empty.
  bool discover_symmetries = false;
  SymmetryDiscoveryOptions discovery;
};

/// Writes `{out}/models/obj_{id:06d}.ply` (BOP PLY in mm, textures beside),
/// `{out}/models/models_info.json`, the keypoint files `{out}/kps/{name}_{K}_kps.txt`,
/// `{name}_corners.txt`, `{name}_center.txt` (metres; the reference's names) and the same as
/// `{out}/models/kps/obj_{id:06d}_{K}_kps.txt` etc. (read by data::LoadBopObjectModels). With
/// discover_symmetries, entries with an empty symmetry are given the discovered one (in `entries`,
/// too). Returns the models_info records by id.
std::map<int, geometry::BopModelInfo> WriteModelSet(std::vector<ModelEntry>& entries,
                                                    const std::string& out,
                                                    const ModelSetOptions& options = {});

}  // namespace symfm6d::mesh
