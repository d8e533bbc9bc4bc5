#include "symfm6d/render/bop_writer.h"

#include "symfm6d/core/check.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh_io.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <map>

namespace symfm6d::render {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json RowMajor(const Eigen::Matrix3d& m) {
  json out = json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.push_back(m(r, c));
  }
  return out;
}

json Millimetres(const Eigen::Vector3d& t) {
  return json::array({t.x() * 1000.0, t.y() * 1000.0, t.z() * 1000.0});
}

json Box(const Eigen::Vector4i& box) { return json::array({box[0], box[1], box[2], box[3]}); }

}  // namespace

void WriteImage(const std::string& path,
                const cv::Mat& image,
                int compression,
                bool bilevel,
                int jpeg_quality) {
  std::vector<int> params;
  if (compression >= 0) params = {cv::IMWRITE_PNG_COMPRESSION, compression};
  if (bilevel) params.insert(params.end(), {cv::IMWRITE_PNG_BILEVEL, 1});
  if (jpeg_quality > 0) params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  bool ok = false;
  try {
    ok = cv::imwrite(path, image, params);
  } catch (const cv::Exception& e) {
    SYMFM6D_THROW("cannot write image '", path, "': ", e.what());
  }
  SYMFM6D_CHECK(ok, "cannot write image '", path, "'");
}

std::string CreateSceneTemporary(const std::string& final_dir,
                                 const std::vector<std::string>& subfolders) {
  const fs::path final_path(final_dir);
  std::error_code error;
  SYMFM6D_CHECK(!fs::exists(final_path, error), "scene folder '", final_dir, "' already exists");
  const fs::path temp_dir =
      final_path.parent_path() / ("." + final_path.filename().string() + ".tmp");
  fs::remove_all(temp_dir, error);
  fs::create_directories(temp_dir, error);
  SYMFM6D_CHECK(!error, "cannot create folder '", temp_dir.string(), "': ", error.message());
  for (const std::string& sub : subfolders) {
    fs::create_directories(temp_dir / sub, error);
    SYMFM6D_CHECK(!error, "cannot create folder '", (temp_dir / sub).string(),
                  "': ", error.message());
  }
  return temp_dir.string();
}

void CommitSceneTemporary(const std::string& temp_dir, const std::string& final_dir) {
  std::error_code error;
  fs::rename(temp_dir, final_dir, error);
  SYMFM6D_CHECK(!error, "cannot rename '", temp_dir, "' to '", final_dir, "': ", error.message());
}

int RemoveHiddenTemporaries(const std::string& parent_dir) {
  std::error_code error;
  if (!fs::is_directory(parent_dir, error)) return 0;
  int removed = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(parent_dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.size() > 5 && name[0] == '.' &&
        name.compare(name.size() - 4, 4, ".tmp") == 0) {
      fs::remove_all(entry.path());
      ++removed;
    }
  }
  return removed;
}

void BopWriteOptions::Check() const {
  SYMFM6D_CHECK(depth_scale > 0 && std::isfinite(depth_scale), "depth_scale must be positive, got ",
                depth_scale);
  SYMFM6D_CHECK(png_compression >= -1 && png_compression <= 9,
                "png_compression must be in [-1, 9], got ", png_compression);
}

std::string BopSceneDir(const std::string& dataset_dir, const std::string& split, int scene_id) {
  return (fs::path(dataset_dir) / split / io::BopId(scene_id)).string();
}

bool BopSceneExists(const std::string& dataset_dir, const std::string& split, int scene_id) {
  std::error_code error;
  return fs::is_directory(BopSceneDir(dataset_dir, split, scene_id), error);
}

int RemoveStaleSceneTemporaries(const std::string& dataset_dir, const std::string& split) {
  return RemoveHiddenTemporaries((fs::path(dataset_dir) / split).string());
}

void WriteBopModels(const std::string& dataset_dir, const std::vector<CatalogueObject>& catalogue) {
  const fs::path models = fs::path(dataset_dir) / "models";
  const fs::path models_eval = fs::path(dataset_dir) / "models_eval";
  fs::create_directories(models);
  fs::create_directories(models_eval);
  std::map<int, geometry::BopModelInfo> infos;
  json names = json::object();
  for (const CatalogueObject& object : catalogue) {
    SYMFM6D_CHECK(infos.count(object.obj_id) == 0, "WriteBopModels: obj_id ", object.obj_id,
                  " appears twice in the catalogue");
    const std::string file = "obj_" + io::BopId(object.obj_id) + ".ply";
    mesh::WriteBopPly(object.mesh, (models / file).string());
    mesh::WriteBopPly(mesh::SubdivideLongEdges(object.mesh, kModelsEvalMaxEdgeM),
                      (models_eval / file).string());
    infos[object.obj_id] = mesh::ComputeBopModelInfo(object.mesh, object.symmetry);
    names[std::to_string(object.obj_id)] = object.name;
  }
  mesh::WriteBopModelsInfo((models / "models_info.json").string(), infos);
  mesh::WriteFileAtomic((models / "models_names.json").string(), names.dump(2) + "\n");
}

void WriteBopCameraJson(const std::string& dataset_dir,
                        const geometry::PinholeCamera& camera,
                        double depth_scale) {
  const json out = {{"fx", camera.fx},           {"fy", camera.fy},       {"cx", camera.cx},
                    {"cy", camera.cy},           {"width", camera.width}, {"height", camera.height},
                    {"depth_scale", depth_scale}};
  mesh::WriteFileAtomic((fs::path(dataset_dir) / "camera.json").string(), out.dump(2) + "\n");
}

std::string BopSceneCameraJson(const SyntheticScene& scene, double depth_scale, bool true_poses) {
  json out = json::object();
  for (size_t im = 0; im < scene.views.size(); ++im) {
    const SceneView& view = scene.views[im];
    const geometry::Rigid3d& pose =
        true_poses ? view.cam_from_world : view.annotated_cam_from_world;
    out[std::to_string(im)] = {{"cam_K", RowMajor(view.camera.K())},
                               {"depth_scale", depth_scale},
                               {"cam_R_w2c", RowMajor(pose.rotation())},
                               {"cam_t_w2c", Millimetres(pose.translation())}};
  }
  return out.dump(2) + "\n";
}

std::string BopSceneGtJson(const SyntheticScene& scene) {
  json out = json::object();
  for (size_t im = 0; im < scene.views.size(); ++im) {
    json list = json::array();
    for (const ObjectView& object : scene.views[im].objects) {
      list.push_back({{"obj_id", object.obj_id},
                      {"cam_R_m2c", RowMajor(object.cam_from_obj.rotation())},
                      {"cam_t_m2c", Millimetres(object.cam_from_obj.translation())}});
    }
    out[std::to_string(im)] = list;
  }
  return out.dump(2) + "\n";
}

std::string BopSceneGtInfoJson(const SyntheticScene& scene) {
  json out = json::object();
  for (size_t im = 0; im < scene.views.size(); ++im) {
    json list = json::array();
    for (const ObjectView& object : scene.views[im].objects) {
      const io::BopGtInfo& info = object.info;
      list.push_back({{"bbox_obj", Box(info.bbox_obj)},
                      {"bbox_visib", Box(info.bbox_visib)},
                      {"px_count_all", info.px_count_all},
                      {"px_count_valid", info.px_count_valid},
                      {"px_count_visib", info.px_count_visib},
                      {"visib_fract", info.visib_fract}});
    }
    out[std::to_string(im)] = list;
  }
  return out.dump(2) + "\n";
}

cv::Mat DepthToUint16(const cv::Mat& depth_m,
                      double units_per_m,
                      const geometry::PinholeCamera* ray_camera,
                      DepthUnitCounts* counts) {
  SYMFM6D_CHECK(depth_m.type() == CV_32FC1, "DepthToUint16: depth must be CV_32FC1");
  SYMFM6D_CHECK(units_per_m > 0, "DepthToUint16: units_per_m must be positive");
  cv::Mat out(depth_m.size(), CV_16UC1);
  DepthUnitCounts found;
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* in = depth_m.ptr<float>(v);
    uint16_t* row = out.ptr<uint16_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      double z = in[u];
      if (!(z > 0)) {
        row[u] = 0;
        continue;
      }
      if (ray_camera != nullptr) {
        // cos(arctan(r / f)) = 1 / sqrt(1 + (r / f)²), r in pixels, f = fx (the reader's rule).
        const double du = (u - ray_camera->cx) / ray_camera->fx;
        const double dv = (v - ray_camera->cy) / ray_camera->fx;
        z /= std::sqrt(1.0 + du * du + dv * dv);
      }
      const double units = std::round(z * units_per_m);
      ++found.valid;
      if (units > 65535) ++found.lost;
      row[u] = units > 0 && units <= 65535 ? static_cast<uint16_t>(units) : 0;
    }
  }
  if (counts != nullptr) {
    counts->valid += found.valid;
    counts->lost += found.lost;
  }
  return out;
}

void WriteBopScene(const std::string& dataset_dir,
                   const std::string& split,
                   int scene_id,
                   const SyntheticScene& scene,
                   const BopWriteOptions& options) {
  options.Check();
  SYMFM6D_CHECK(scene_id >= 0, "WriteBopScene: negative scene id ", scene_id);
  const std::string final_dir = BopSceneDir(dataset_dir, split, scene_id);
  const fs::path temp_dir = CreateSceneTemporary(final_dir, {"rgb", "depth", "mask", "mask_visib"});
  const int compression = options.png_compression;
  cv::Mat bgr;
  for (size_t im = 0; im < scene.views.size(); ++im) {
    const SceneView& view = scene.views[im];
    const std::string name = io::BopId(static_cast<int>(im));
    cv::cvtColor(view.rgb, bgr, cv::COLOR_RGB2BGR);
    WriteImage((temp_dir / "rgb" / (name + ".png")).string(), bgr, compression);
    WriteImage((temp_dir / "depth" / (name + ".png")).string(),
               DepthToUint16(view.depth, 1000.0 / options.depth_scale), compression);
    for (size_t gt = 0; gt < view.objects.size(); ++gt) {
      const std::string mask_name = name + "_" + io::BopId(static_cast<int>(gt)) + ".png";
      WriteImage((temp_dir / "mask" / mask_name).string(), view.objects[gt].mask, compression,
                 options.bilevel_masks);
      WriteImage((temp_dir / "mask_visib" / mask_name).string(), view.objects[gt].mask_visib,
                 compression, options.bilevel_masks);
    }
  }
  mesh::WriteFileAtomic((temp_dir / "scene_camera.json").string(),
                        BopSceneCameraJson(scene, options.depth_scale, false));
  bool poses_differ = false;
  for (const SceneView& view : scene.views) {
    poses_differ = poses_differ ||
                   view.cam_from_world.ToMatrix4() != view.annotated_cam_from_world.ToMatrix4();
  }
  if (poses_differ) {
    mesh::WriteFileAtomic((temp_dir / "scene_camera_true.json").string(),
                          BopSceneCameraJson(scene, options.depth_scale, true));
  }
  mesh::WriteFileAtomic((temp_dir / "scene_gt.json").string(), BopSceneGtJson(scene));
  mesh::WriteFileAtomic((temp_dir / "scene_gt_info.json").string(), BopSceneGtInfoJson(scene));
  CommitSceneTemporary(temp_dir.string(), final_dir);
}

}  // namespace symfm6d::render
