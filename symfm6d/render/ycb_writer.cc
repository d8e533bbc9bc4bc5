#include "symfm6d/render/ycb_writer.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/core/text.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/io/mvycb.h"
#include "symfm6d/io/ycb.h"
#include "symfm6d/io/ycb_meta.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/render/bop_writer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

namespace symfm6d::render {
namespace {

namespace fs = std::filesystem;

std::string PointsText(const Eigen::Matrix3Xd& points) {
  std::ostringstream text;
  text.precision(9);
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    text << points(0, i) << " " << points(1, i) << " " << points(2, i) << "\n";
  }
  return text.str();
}

std::string LinesText(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}

// Keypoint files for every catalogue object under `folder`, named by `name_of(object)`.
template <typename NameOf>
void WriteKeypointFolder(const std::string& folder,
                         const std::vector<CatalogueObject>& catalogue,
                         NameOf name_of) {
  for (const CatalogueObject& object : catalogue) {
    mesh::WriteKeypointFiles(
        folder, name_of(object),
        mesh::FpsKeypoints(object.mesh, 8, 10000, static_cast<uint64_t>(object.obj_id)));
  }
}

void CheckSceneId(int id, int max, const char* what) {
  SYMFM6D_CHECK(id >= 0 && id <= max, what, " must be in [0, ", max, "], got ", id);
}

void WriteRgbImage(const std::string& path, const cv::Mat& rgb, int compression, int jpeg) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  WriteImage(path, bgr, compression, false, jpeg);
}

// "[a, b, c, d]" rows of a 4×4 matrix in YAML flow style.
std::string YamlMatrix(const Eigen::Matrix4d& m) {
  std::ostringstream text;
  text.precision(12);
  for (int r = 0; r < 4; ++r) {
    text << "  - [";
    for (int c = 0; c < 4; ++c) text << (c ? ", " : "") << m(r, c);
    text << "]\n";
  }
  return text.str();
}

}  // namespace

void YcbWriteOptions::Check() const {
  SYMFM6D_CHECK(std::isfinite(factor_depth) && factor_depth > 0,
                "factor_depth must be positive, got ", factor_depth);
  SYMFM6D_CHECK(png_compression >= -1 && png_compression <= 9,
                "png_compression must be in [-1, 9], got ", png_compression);
  SYMFM6D_CHECK(jpeg_quality >= 1 && jpeg_quality <= 100, "jpeg_quality must be in [1, 100], got ",
                jpeg_quality);
  SYMFM6D_CHECK(model_points >= 1, "model_points must be >= 1, got ", model_points);
}

std::vector<std::string> ClassNamesById(const std::vector<CatalogueObject>& catalogue) {
  int max_id = 0;
  for (const CatalogueObject& object : catalogue) {
    SYMFM6D_CHECK(object.obj_id >= 1, "catalogue object '", object.name,
                  "' needs an obj_id >= 1, got ", object.obj_id);
    max_id = std::max(max_id, object.obj_id);
  }
  std::vector<std::string> names(static_cast<size_t>(max_id));
  for (int id = 1; id <= max_id; ++id)
    names[static_cast<size_t>(id - 1)] = core::FormatInt("unused_%03d", id);
  for (const CatalogueObject& object : catalogue) {
    SYMFM6D_CHECK(!object.name.empty() && object.name.find_first_of(" /\\\n") == std::string::npos,
                  "catalogue object ", object.obj_id, ": name '", object.name,
                  "' must be non-empty without spaces or slashes");
    names[static_cast<size_t>(object.obj_id - 1)] = object.name;
  }
  return names;
}

void WriteYcbStyleModels(const std::string& root,
                         const std::vector<CatalogueObject>& catalogue,
                         const YcbWriteOptions& options) {
  options.Check();
  const fs::path models = fs::path(root) / "models";
  std::map<int, geometry::BopModelInfo> infos;
  for (const CatalogueObject& object : catalogue) {
    SYMFM6D_CHECK(infos.count(object.obj_id) == 0, "obj_id ", object.obj_id,
                  " appears twice in the catalogue");
    fs::create_directories(models / object.name);
    const mesh::SurfaceSamples samples = mesh::SampleSurface(object.mesh, options.model_points,
                                                             static_cast<uint64_t>(object.obj_id));
    core::WriteFileAtomic((models / object.name / "points.xyz").string(),
                          PointsText(samples.points));
    infos[object.obj_id] = mesh::ComputeBopModelInfo(object.mesh, object.symmetry);
  }
  mesh::WriteBopModelsInfo((models / "models_info.json").string(), infos);
}

// ---------------------------------------------------------------------------------------------
// YCB-Video.

void WriteYcbDatasetFiles(const std::string& root,
                          const std::vector<CatalogueObject>& catalogue,
                          const YcbWriteOptions& options) {
  WriteYcbStyleModels(root, catalogue, options);
  const fs::path config = fs::path(root) / "dataset_config";
  fs::create_directories(config);
  core::WriteFileAtomic((config / "classes.txt").string(), LinesText(ClassNamesById(catalogue)));
  WriteKeypointFolder((config / "ycb_kps").string(), catalogue,
                      [](const CatalogueObject& object) { return object.name; });
}

std::string YcbVideoDir(const std::string& root, int video) {
  return (fs::path(root) / "data" / core::FormatInt("%04d", video)).string();
}

std::vector<std::string> YcbVideoItems(const std::string& root, int video) {
  return io::ListYcbFolderItems(root, core::FormatInt("data/%04d", video));
}

cv::Mat ClassLabelImage(const SceneView& view) {
  int max_id = 0;
  for (const ObjectView& object : view.objects) max_id = std::max(max_id, object.obj_id);
  cv::Mat label = cv::Mat::zeros(view.instance.size(), max_id > 255 ? CV_16UC1 : CV_8UC1);
  for (int y = 0; y < view.instance.rows; ++y) {
    const int32_t* in = view.instance.ptr<int32_t>(y);
    for (int x = 0; x < view.instance.cols; ++x) {
      if (in[x] < 0 || in[x] >= static_cast<int>(view.objects.size())) continue;
      const int id = view.objects[static_cast<size_t>(in[x])].obj_id;
      if (max_id > 255) {
        label.at<uint16_t>(y, x) = static_cast<uint16_t>(id);
      } else {
        label.at<uint8_t>(y, x) = static_cast<uint8_t>(id);
      }
    }
  }
  return label;
}

void WriteYcbVideo(const std::string& root,
                   int video,
                   const SyntheticScene& scene,
                   const YcbWriteOptions& options) {
  options.Check();
  CheckSceneId(video, 9999, "YCB-Video video number");
  fs::create_directories(fs::path(root) / "data");
  const std::string final_dir = YcbVideoDir(root, video);
  const fs::path temp_dir = CreateSceneTemporary(final_dir, {});
  for (size_t im = 0; im < scene.views.size(); ++im) {
    const SceneView& view = scene.views[im];
    const std::string prefix =
        (temp_dir / core::FormatInt("%06d", static_cast<int>(im) + 1)).string();
    WriteRgbImage(prefix + "-color.png", view.rgb, options.png_compression, 0);
    WriteImage(prefix + "-depth.png", DepthToUint16(view.depth, options.factor_depth),
               options.png_compression);
    WriteImage(prefix + "-label.png", ClassLabelImage(view), options.png_compression);
    io::YcbMeta meta;
    meta.factor_depth = options.factor_depth;
    meta.camera = view.camera;
    meta.cam_from_world = view.annotated_cam_from_world;
    std::vector<Eigen::Vector2d> centres;
    for (const ObjectView& object : view.objects) {
      if (object.info.px_count_visib <= 0) continue;
      meta.cls_indexes.push_back(object.obj_id);
      meta.cam_from_obj.push_back(object.cam_from_obj);
      const Eigen::Vector3d origin = object.cam_from_obj.translation();
      centres.push_back(origin.z() > 0 ? view.camera.Project(origin) : Eigen::Vector2d(-1, -1));
    }
    Eigen::Matrix2Xd centre(2, static_cast<Eigen::Index>(centres.size()));
    for (size_t k = 0; k < centres.size(); ++k)
      centre.col(static_cast<Eigen::Index>(k)) = centres[k];
    meta.center = centre;
    io::YcbMetaWriteOptions meta_options;
    meta_options.compress = options.compress_meta;
    io::WriteYcbMeta(prefix + "-meta.mat", meta, meta_options);
  }
  CommitSceneTemporary(temp_dir.string(), final_dir);
}

void WriteYcbItemList(const std::string& root,
                      const std::string& split,
                      const std::vector<int>& videos) {
  SYMFM6D_CHECK(!split.empty() && split.find('/') == std::string::npos, "YCB-Video split name '",
                split, "' must be non-empty without '/'");
  std::vector<std::string> items;
  for (const int video : videos) {
    for (std::string& item : YcbVideoItems(root, video)) items.push_back(std::move(item));
  }
  const fs::path config = fs::path(root) / "dataset_config";
  fs::create_directories(config);
  core::WriteFileAtomic((config / (split + "_data_list.txt")).string(), LinesText(items));
}

// ---------------------------------------------------------------------------------------------
// MV-YCB.

void WriteMvYcbDatasetFiles(const std::string& root,
                            const std::vector<CatalogueObject>& catalogue,
                            const YcbWriteOptions& options) {
  WriteYcbStyleModels(root, catalogue, options);
  const fs::path config = fs::path(root) / "dataset_config";
  fs::create_directories(config);
  fs::create_directories(fs::path(root) / "data");
  core::WriteFileAtomic((config / "classes_with_numbers.txt").string(),
                        LinesText(ClassNamesById(catalogue)));
  WriteKeypointFolder(
      (fs::path(root) / "obj_kps").string(), catalogue,
      [](const CatalogueObject& object) { return io::MvYcbClasses::ShortName(object.name); });
}

std::string MvYcbSequenceDir(const std::string& root, int sequence) {
  return (fs::path(root) / "data" / core::FormatInt("sequence%09d", sequence)).string();
}

double WriteMvYcbSequence(const std::string& root,
                          int sequence,
                          const SyntheticScene& scene,
                          const std::vector<CatalogueObject>& catalogue,
                          const YcbWriteOptions& options) {
  options.Check();
  CheckSceneId(sequence, 999999999, "MV-YCB sequence number");
  const geometry::PinholeCamera expected = io::SymMovCamCamera();
  std::map<int, std::string> short_names;
  for (const CatalogueObject& object : catalogue) {
    short_names[object.obj_id] = io::MvYcbClasses::ShortName(object.name);
  }
  for (const SceneView& view : scene.views) {
    const geometry::PinholeCamera& camera = view.camera;
    SYMFM6D_CHECK(
        camera.width == expected.width && camera.height == expected.height &&
            std::abs(camera.fx - expected.fx) < 1e-6 && std::abs(camera.fy - expected.fy) < 1e-6 &&
            std::abs(camera.cx - expected.cx) < 1e-6 && std::abs(camera.cy - expected.cy) < 1e-6,
        "MV-YCB output needs the SymMovCam camera (640x480, fx = fy = 497.7778, cx 320, "
        "cy 240; generate config keys width, height, fx, fy, cx, cy), got ",
        camera.width, "x", camera.height, " fx ", camera.fx);
  }
  const std::string final_dir = MvYcbSequenceDir(root, sequence);
  const fs::path temp_dir =
      CreateSceneTemporary(final_dir, {"images", "depth", "segment", "poses"});
  DepthUnitCounts depth_counts;
  for (size_t im = 0; im < scene.views.size(); ++im) {
    const SceneView& view = scene.views[im];
    const geometry::PinholeCamera& camera = view.camera;
    const int frame = io::kMvYcbFirstFrame + static_cast<int>(im);
    WriteRgbImage((temp_dir / "images" / core::FormatInt("frame%04d.jpg", frame)).string(),
                  view.rgb, -1, options.jpeg_quality);
    WriteImage((temp_dir / "depth" / core::FormatInt("depth%04d.png", frame)).string(),
               DepthToUint16(view.depth, io::kMvYcbDepthUnitsPerMetre, &camera, &depth_counts),
               options.png_compression);
    WriteImage((temp_dir / "segment" / core::FormatInt("segment%04d.png", frame)).string(),
               ClassLabelImage(view), options.png_compression);
    // `cam`: Blender camera → world = world_from_cam with columns 1 and 2 negated.
    Eigen::Matrix4d cam = view.annotated_cam_from_world.Inverse().ToMatrix4();
    cam.col(1) *= -1.0;
    cam.col(2) *= -1.0;
    std::string yaml = "cam:\n" + YamlMatrix(cam);
    std::map<int, int> instance_of_id;
    for (const ObjectView& object : view.objects) {
      const auto name = short_names.find(object.obj_id);
      SYMFM6D_CHECK(name != short_names.end(), "WriteMvYcbSequence: obj_id ", object.obj_id,
                    " is not in the catalogue");
      Eigen::Matrix4d matrix = object.cam_from_obj.ToMatrix4();
      matrix.row(1) *= -1.0;  // The reader negates row 1 back.
      yaml += name->second + core::FormatInt(".%03d", instance_of_id[object.obj_id]++) + ":\n";
      yaml += "  in_frame: " + std::string(object.info.px_count_visib > 0 ? "true" : "false") +
              "\n  matrix:\n";
      std::string rows = YamlMatrix(matrix);
      std::string indented;
      std::istringstream lines(rows);
      for (std::string line; std::getline(lines, line);) indented += "  " + line + "\n";
      yaml += indented;
    }
    core::WriteFileAtomic((temp_dir / "poses" / core::FormatInt("pose%04d.yaml", frame)).string(),
                          yaml);
  }
  CommitSceneTemporary(temp_dir.string(), final_dir);
  return depth_counts.valid > 0
             ? static_cast<double>(depth_counts.lost) / static_cast<double>(depth_counts.valid)
             : 0.0;
}

void WriteMvYcbSplit(const std::string& root,
                     const std::string& split,
                     const std::vector<int>& sequences) {
  SYMFM6D_CHECK(!split.empty() && split.find('/') == std::string::npos, "MV-YCB split name '",
                split, "' must be non-empty without '/'");
  std::vector<std::string> lines;
  for (const int sequence : sequences) lines.push_back(std::to_string(sequence));
  const fs::path sets = fs::path(root) / "image_sets";
  fs::create_directories(sets);
  core::WriteFileAtomic((sets / (split + ".txt")).string(), LinesText(lines));
}

std::string FormatSceneDir(io::DatasetFormat format,
                           const std::string& root,
                           const std::string& split,
                           int scene_id) {
  switch (format) {
    case io::DatasetFormat::kBop:
      return BopSceneDir(root, split, scene_id);
    case io::DatasetFormat::kYcbv:
      return YcbVideoDir(root, scene_id);
    case io::DatasetFormat::kMvYcb:
      return MvYcbSequenceDir(root, scene_id);
  }
  return {};
}

int RemoveStaleFormatTemporaries(io::DatasetFormat format,
                                 const std::string& root,
                                 const std::string& split) {
  if (format == io::DatasetFormat::kBop) return RemoveStaleSceneTemporaries(root, split);
  return RemoveHiddenTemporaries((fs::path(root) / "data").string());
}

}  // namespace symfm6d::render
