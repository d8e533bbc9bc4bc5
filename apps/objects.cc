// symfm6d_objects: prepare object models for training, from your own meshes or the built-in set.
//
//   symfm6d_objects prepare MESH_DIR --out DATASET [--scale 0.001 | --size-cm 12 [--max-faces N]]
//       [--keypoints 8] [--discover-symmetries] [--samples 10000] [--keypoint-method sift-fps|fps]
//   symfm6d_objects builtin --out DATASET [--extras] [--objects 1,13,21]
//
// Writes DATASET/models/obj_{id:06d}.ply (BOP PLY, mm, textures beside), models_info.json
// (diameter, box, symmetries in BOP form), the keypoints (SIFT-FPS as FFB6D, render/keypoints.h,
// falling back to FPS on the surface for featureless meshes; or plain FPS), bounding-box corners
// and centre
// as DATASET/models/kps/obj_{id:06d}_{K}_kps.txt (what training reads) and under the reference's
// names DATASET/kps/{name}_{K}_kps.txt, {name}_corners.txt, {name}_center.txt (metres).
// prepare reads every .ply/.obj/.off/.stl of MESH_DIR (ids from obj_NNNNNN names, else the
// position in file-name order), multiplied by --scale into metres, or, with --size-cm (meshes in
// arbitrary units such as the scans of scripts/fetch_scans.sh), prepared as scans
// (mesh/scanned_objects.h): centred on the bounding box, longest side scaled to --size-cm,
// decimated above --max-faces, untextured ones given a procedural texture; --discover-symmetries
// finds each object's symmetry axes and orders (mesh/symmetry_discovery.h). builtin writes the
// built-in YCB-Video-like objects with their exact symmetries.
#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/text.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/mesh/model_set.h"
#include "symfm6d/mesh/scanned_objects.h"
#include "symfm6d/render/keypoints.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

struct ObjectsFlags {
  std::string dir;
  std::string out;
  double scale = 1.0;
  double size_cm = 0;  // 0: use scale.
  int max_faces = 20000;
  int keypoints = 8;
  int samples = 10000;
  bool discover = false;
  std::string keypoint_method = "sift-fps";
  bool extras = false;
  std::string objects;
};

std::string SymmetryText(const geometry::ObjectSymmetry& symmetry) {
  if (symmetry.empty()) return "none";
  std::string text;
  if (!symmetry.continuous.empty())
    text += std::to_string(symmetry.continuous.size()) + " continuous axis";
  if (!symmetry.discrete.empty()) {
    if (!text.empty()) text += " + ";
    text += std::to_string(symmetry.discrete.size()) + " discrete rotation(s)";
  }
  return text;
}

void Write(std::vector<mesh::ModelEntry>& entries,
           const ObjectsFlags& flags,
           const CommonFlags& common) {
  SYMFM6D_CHECK(flags.keypoints >= 1, "--keypoints must be >= 1, got ", flags.keypoints);
  SYMFM6D_CHECK(flags.samples >= flags.keypoints, "--samples must be >= --keypoints, got ",
                flags.samples);
  mesh::ModelSetOptions options;
  options.num_keypoints = flags.keypoints;
  options.num_samples = flags.samples;
  options.seed = common.seed;
  options.discover_symmetries = flags.discover;
  options.discovery.seed = common.seed;
  SYMFM6D_CHECK(flags.keypoint_method == "sift-fps" || flags.keypoint_method == "fps",
                "--keypoint-method must be sift-fps or fps, got '", flags.keypoint_method, "'");
  std::map<int, std::string> keypoint_notes;
  if (flags.keypoint_method == "sift-fps") {
    options.keypoints = [&](const mesh::ModelEntry& entry) {
      render::SiftFpsOptions sift;
      sift.num_keypoints = flags.keypoints;
      sift.fps_samples = flags.samples;
      sift.min_sift_points = std::max(sift.min_sift_points, flags.keypoints);
      sift.seed = common.seed;
      const render::SiftFpsResult result = render::SiftFpsKeypoints(entry.mesh, sift);
      keypoint_notes[entry.id] =
          result.fell_back ? "FPS (" + std::to_string(result.sift_points) + " SIFT points)"
                           : "SIFT-FPS of " + std::to_string(result.sift_points);
      if (result.fell_back) {
        SYMFM6D_LOG_WARNING("{}: only {} SIFT points (featureless texture?): FPS on the surface",
                            entry.name, result.sift_points);
      }
      return result.keypoints;
    };
  }
  core::Timer timer;
  const std::map<int, geometry::BopModelInfo> infos =
      mesh::WriteModelSet(entries, flags.out, options);
  std::printf(
      "| id | name | vertices | diameter mm | size mm | symmetry | keypoints |\n"
      "|--:|:--|--:|--:|:--|:--|:--|\n");
  for (const mesh::ModelEntry& entry : entries) {
    const geometry::BopModelInfo& info = infos.at(entry.id);
    const auto note = keypoint_notes.find(entry.id);
    std::printf("| %d | %s | %d | %.1f | %.0f x %.0f x %.0f | %s | %s |\n", entry.id,
                entry.name.c_str(), entry.mesh.num_vertices(), info.diameter_mm, info.size_mm.x(),
                info.size_mm.y(), info.size_mm.z(), SymmetryText(entry.symmetry).c_str(),
                note == keypoint_notes.end() ? "FPS" : note->second.c_str());
    if (info.diameter_mm < 10 || info.diameter_mm > 2000) {
      SYMFM6D_LOG_WARNING(
          "{}: diameter {:.1f} mm is unusual for a tabletop object; is --scale "
          "right (0.001 for meshes in millimetres)?",
          entry.name, info.diameter_mm);
    }
  }
  std::printf("wrote %zu objects to %s/models and %s/kps in %.1f s\n", entries.size(),
              flags.out.c_str(), flags.out.c_str(), timer.ElapsedSeconds());
}

void RunPrepare(const CommonFlags& common, const ObjectsFlags& flags) {
  SYMFM6D_CHECK(std::isfinite(flags.scale) && flags.scale > 0, "--scale must be positive, got ",
                flags.scale);
  SYMFM6D_CHECK(std::isfinite(flags.size_cm) && flags.size_cm >= 0 && flags.size_cm <= 200,
                "--size-cm must be in (0, 200] (0: off), got ", flags.size_cm);
  std::vector<mesh::ModelEntry> entries =
      mesh::ReadModelFolder(flags.dir, flags.size_cm > 0 ? 1.0 : flags.scale);
  if (flags.size_cm > 0) {
    SYMFM6D_CHECK(flags.max_faces == 0 || flags.max_faces >= 100,
                  "--max-faces must be 0 (keep all) or >= 100, got ", flags.max_faces);
    mesh::ScanOptions scan;
    scan.size_m = flags.size_cm / 100;
    scan.max_faces = flags.max_faces;
    scan.seed = common.seed;
    for (mesh::ModelEntry& entry : entries) {
      const int faces = entry.mesh.num_faces();
      entry.mesh = mesh::PrepareScan(entry.mesh, entry.name, scan);
      SYMFM6D_LOG_INFO("{}: {} faces -> {}, longest side {:.1f} cm{}", entry.name, faces,
                       entry.mesh.num_faces(), flags.size_cm,
                       entry.mesh.has_texture() ? ", textured" : "");
    }
  }
  Write(entries, flags, common);
}

void RunBuiltin(const CommonFlags& common, const ObjectsFlags& flags) {
  std::vector<mesh::BuiltinObject> objects = mesh::BuiltinObjects();
  if (flags.extras) {
    for (mesh::BuiltinObject& extra : mesh::ExtraSymmetricObjects()) {
      objects.push_back(std::move(extra));
    }
  }
  std::vector<mesh::ModelEntry> entries;
  const std::vector<std::string> wanted = core::SplitList(flags.objects);
  for (mesh::BuiltinObject& object : objects) {
    if (!wanted.empty() &&
        std::find(wanted.begin(), wanted.end(), std::to_string(object.id)) == wanted.end()) {
      continue;
    }
    entries.push_back({object.id, object.name, std::move(object.mesh), object.symmetry});
  }
  SYMFM6D_CHECK(!entries.empty(), "--objects '", flags.objects,
                "' names no built-in object (ids 1-21; 22-24 with --extras)");
  Write(entries, flags, common);
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_objects: object models, keypoints and symmetries for training");
  app.require_subcommand(1);
  CommonFlags common;
  ObjectsFlags flags;
  common.Add(&app);
  CLI::App* prepare = app.add_subcommand("prepare", "models from a folder of meshes");
  prepare->add_option("dir", flags.dir, "folder of .ply/.obj/.off/.stl meshes")->required();
  CLI::Option* scale =
      prepare->add_option("--scale", flags.scale, "mesh units to metres (0.001 for millimetres)")
          ->capture_default_str();
  prepare
      ->add_option("--size-cm", flags.size_cm,
                   "prepare as scans (any units): centre, scale the longest side to this, "
                   "decimate, texture untextured meshes (0: off, use --scale)")
      ->excludes(scale);
  prepare->add_option("--max-faces", flags.max_faces, "with --size-cm: decimate above (0: never)")
      ->capture_default_str();
  prepare->add_flag("--discover-symmetries", flags.discover,
                    "find symmetry axes and orders (else: none)");
  CLI::App* builtin = app.add_subcommand("builtin", "the built-in YCB-Video-like objects");
  builtin->add_flag("--extras", flags.extras, "also the extra symmetric objects (22-24)");
  builtin->add_option("--objects", flags.objects, "comma-separated ids (default: all)");
  for (CLI::App* sub : {prepare, builtin}) {
    sub->add_option("--out", flags.out, "dataset folder to write models/ and kps/ into")
        ->required();
    sub->add_option("--keypoints", flags.keypoints, "FPS keypoints per object")
        ->capture_default_str();
    sub->add_option("--samples", flags.samples, "surface samples of the FPS keypoints")
        ->capture_default_str();
    sub->add_option("--keypoint-method", flags.keypoint_method,
                    "sift-fps (FFB6D's: SIFT points of 60 renderings, then FPS) or fps")
        ->capture_default_str();
  }
  return RunApp(&app, argc, argv, [&] {
    symfm6d::core::SetLogLevel(symfm6d::core::ParseLogLevel(common.log_level));
    if (prepare->parsed()) {
      RunPrepare(common, flags);
    } else {
      RunBuiltin(common, flags);
    }
  });
}
