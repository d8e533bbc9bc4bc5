#include "symfm6d/mesh/model_set.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <set>

namespace symfm6d::mesh {
namespace {

namespace fs = std::filesystem;

// The number of a BOP model name "obj_000012", or -1.
int BopObjectId(const std::string& stem) {
  if (stem.size() <= 4 || stem.rfind("obj_", 0) != 0) return -1;
  const std::string digits = stem.substr(4);
  if (!std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); })) {
    return -1;
  }
  return digits.size() <= 9 ? std::stoi(digits) : -1;
}

}  // namespace

std::vector<ModelEntry> ReadModelFolder(const std::string& folder, double unit_scale) {
  SYMFM6D_CHECK(fs::is_directory(folder), folder, ": model folder does not exist");
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    std::string extension = entry.path().extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    if (entry.is_regular_file() && (extension == ".ply" || extension == ".obj" ||
                                    extension == ".off" || extension == ".stl")) {
      files.push_back(entry.path());
    }
  }
  SYMFM6D_CHECK(!files.empty(), folder, ": no .ply, .obj, .off or .stl meshes in the model folder");
  std::sort(files.begin(), files.end());
  std::vector<ModelEntry> entries;
  std::set<int> ids;
  for (size_t i = 0; i < files.size(); ++i) {
    ModelEntry entry;
    entry.name = files[i].stem().string();
    const int bop_id = BopObjectId(entry.name);
    entry.id = bop_id > 0 ? bop_id : static_cast<int>(i) + 1;
    SYMFM6D_CHECK(ids.insert(entry.id).second, files[i].string(), ": object id ", entry.id,
                  " is used twice in ", folder);
    entry.mesh = ReadMesh(files[i].string(), unit_scale);
    entries.push_back(std::move(entry));
  }
  return entries;
}

std::map<int, geometry::BopModelInfo> WriteModelSet(std::vector<ModelEntry>& entries,
                                                    const std::string& out,
                                                    const ModelSetOptions& options) {
  SYMFM6D_CHECK(!entries.empty(), out, ": no models to write");
  const fs::path models = fs::path(out) / "models";
  const fs::path kps = fs::path(out) / "kps";
  std::error_code error;
  fs::create_directories(models, error);
  SYMFM6D_CHECK(!error, models.string(), ": cannot create folder (", error.message(), ")");
  std::map<int, geometry::BopModelInfo> infos;
  for (ModelEntry& entry : entries) {
    SYMFM6D_CHECK(entry.id >= 1, entry.name, ": object id must be >= 1, got ", entry.id);
    SYMFM6D_CHECK(infos.count(entry.id) == 0, entry.name, ": object id ", entry.id,
                  " is used twice");
    entry.mesh.Check(entry.name);
    if (options.discover_symmetries && entry.symmetry.empty()) {
      entry.symmetry = DiscoverSymmetries(entry.mesh, options.discovery);
      SYMFM6D_LOG_INFO("{}: discovered {} continuous and {} discrete symmetries", entry.name,
                       entry.symmetry.continuous.size(), entry.symmetry.discrete.size());
    }
    char file[32];
    std::snprintf(file, sizeof(file), "obj_%06d.ply", entry.id);
    WriteBopPly(entry.mesh, (models / file).string());
    const ObjectKeypoints keypoints =
        options.keypoints
            ? options.keypoints(entry)
            : FpsKeypoints(entry.mesh, options.num_keypoints, options.num_samples, options.seed);
    // The reference's names, and the names the BOP loader reads (data/dataset.h).
    WriteKeypointFiles(kps.string(), entry.name, keypoints);
    std::snprintf(file, sizeof(file), "obj_%06d", entry.id);
    WriteKeypointFiles((models / "kps").string(), file, keypoints);
    infos[entry.id] = ComputeBopModelInfo(entry.mesh, entry.symmetry);
  }
  WriteBopModelsInfo((models / "models_info.json").string(), infos);
  return infos;
}

}  // namespace symfm6d::mesh
