#include "symfm6d/io/mvycb.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/text.h"
#include "symfm6d/geometry/depth.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/io/text_io.h"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace symfm6d::io {
namespace {

namespace fs = std::filesystem;

std::string KeyWhat(const std::string& path, const std::string& key) {
  return "pose file '" + path + "' key '" + key + "'";
}

// A 4×4 matrix written as 4 rows of 4 numbers or as 16 row-major numbers.
Eigen::Matrix4d ReadMatrix4(const YAML::Node& node, const std::string& what) {
  SYMFM6D_CHECK(node.IsSequence(), what, ": expected a 4x4 matrix (4 rows of 4 numbers)");
  Eigen::Matrix4d m;
  auto number = [&](const YAML::Node& value) {
    SYMFM6D_CHECK(value.IsScalar(), what, ": matrix entries must be numbers");
    double x = 0;
    try {
      x = value.as<double>();
    } catch (const YAML::Exception&) {
      SYMFM6D_THROW(what, ": '", value.Scalar(), "' is not a number");
    }
    SYMFM6D_CHECK(std::isfinite(x), what, ": matrix entries must be finite");
    return x;
  };
  if (node.size() == 16) {
    for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = number(node[i]);
    return m;
  }
  SYMFM6D_CHECK(node.size() == 4, what, ": expected 4 rows (or 16 numbers), got ", node.size());
  for (int r = 0; r < 4; ++r) {
    const YAML::Node row = node[r];
    SYMFM6D_CHECK(row.IsSequence() && row.size() == 4, what, ": row ", r, " must hold 4 numbers");
    for (int c = 0; c < 4; ++c) m(r, c) = number(row[c]);
  }
  return m;
}

// raw / units_per_metre / cos(arctan(r / f)) for every pixel of a CV_16UC1 image.
cv::Mat CorrectMvYcbDepth(const cv::Mat& raw,
                          const std::string& path,
                          const geometry::PinholeCamera& camera,
                          double units_per_metre) {
  camera.Check("SymMovCam camera");
  SYMFM6D_CHECK(std::isfinite(units_per_metre) && units_per_metre > 0, "depth image '", path,
                "': units per metre must be positive, got ", units_per_metre);
  SYMFM6D_CHECK(camera.width <= 0 || (raw.cols == camera.width && raw.rows == camera.height),
                "depth image '", path, "' is ", raw.cols, "x", raw.rows, " but the camera is ",
                camera.width, "x", camera.height);
  cv::Mat depth(raw.rows, raw.cols, CV_32F);
  for (int v = 0; v < raw.rows; ++v) {
    const uint16_t* in = raw.ptr<uint16_t>(v);
    float* out = depth.ptr<float>(v);
    const double dv = (v - camera.cy) / camera.fx;
    for (int u = 0; u < raw.cols; ++u) {
      const double du = (u - camera.cx) / camera.fx;
      // 1 / cos(arctan(r / f)) = sqrt(1 + (r / f)^2).
      out[u] = static_cast<float>(in[u] / units_per_metre * std::sqrt(1.0 + du * du + dv * dv));
    }
  }
  return depth;
}

}  // namespace

geometry::PinholeCamera SymMovCamCamera() {
  return geometry::PinholeCamera{497.7778, 497.7778, 320.0, 240.0, 640, 480};
}

std::string MvYcbClasses::ShortName(const std::string& name) {
  size_t digits = 0;
  while (digits < name.size() && std::isdigit(static_cast<unsigned char>(name[digits]))) ++digits;
  if (digits > 0 && digits < name.size() && name[digits] == '_') return name.substr(digits + 1);
  return name;
}

int MvYcbClasses::IdOf(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name || ShortName(names[i]) == name) return static_cast<int>(i) + 1;
  }
  return 0;
}

MvYcbClasses ReadMvYcbClasses(const std::string& path) {
  MvYcbClasses classes;
  classes.names = ReadNonEmptyLines(path);
  SYMFM6D_CHECK(!classes.names.empty(), "class list '", path, "' is empty");
  return classes;
}

MvYcbPose ReadMvYcbPose(const std::string& path, const MvYcbClasses& classes) {
  std::error_code error;
  SYMFM6D_CHECK(fs::is_regular_file(path, error), "pose file '", path, "' does not exist");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    SYMFM6D_THROW("pose file '", path, "' is not valid YAML: ", e.what());
  }
  SYMFM6D_CHECK(root.IsMap(), "pose file '", path, "': expected a map of `cam` and objects");
  const YAML::Node cam = root["cam"];
  SYMFM6D_CHECK(cam.IsDefined() && !cam.IsNull(), KeyWhat(path, "cam"), ": missing");
  MvYcbPose pose;
  {
    Eigen::Matrix4d world_from_blender_cam = ReadMatrix4(cam, KeyWhat(path, "cam"));
    // Blender camera axes (y up, looking along −z) → OpenCV (y down, along +z): negate columns
    // 1 and 2 (docs/method.md §2).
    world_from_blender_cam.col(1) *= -1.0;
    world_from_blender_cam.col(2) *= -1.0;
    pose.world_from_cam =
        geometry::Rigid3d::FromMatrix(world_from_blender_cam, KeyWhat(path, "cam") + " (rotation)");
  }
  for (auto it = root.begin(); it != root.end(); ++it) {
    std::string key;
    try {
      key = it->first.as<std::string>();
    } catch (const YAML::Exception&) {
      SYMFM6D_THROW("pose file '", path, "': a top-level key is not a string");
    }
    if (key == "cam" || !it->second.IsMap()) continue;
    MvYcbObject object;
    object.key = key;
    const size_t dot = key.rfind('.');
    object.name = dot == std::string::npos ? key : key.substr(0, dot);
    object.cls_id = classes.IdOf(object.name);
    SYMFM6D_CHECK(object.cls_id > 0, KeyWhat(path, key), ": unknown object '", object.name,
                  "' (not in classes_with_numbers.txt)");
    const YAML::Node matrix = it->second["matrix"];
    SYMFM6D_CHECK(matrix.IsDefined() && !matrix.IsNull(), KeyWhat(path, key + ".matrix"),
                  ": missing");
    Eigen::Matrix4d m = ReadMatrix4(matrix, KeyWhat(path, key + ".matrix"));
    m.row(1) *= -1.0;  // The reference negates row 1 of every object pose.
    object.cam_from_obj = geometry::Rigid3d::FromMatrix(
        m, KeyWhat(path, key + ".matrix") + " (rotation after negating row 1)");
    const YAML::Node in_frame = it->second["in_frame"];
    if (in_frame.IsDefined() && in_frame.IsScalar()) {
      try {
        object.in_frame = in_frame.as<bool>();
      } catch (const YAML::Exception&) {
        try {
          object.in_frame = in_frame.as<double>() != 0.0;
        } catch (const YAML::Exception&) {
          SYMFM6D_THROW(KeyWhat(path, key + ".in_frame"), ": expected a boolean, got '",
                        in_frame.Scalar(), "'");
        }
      }
    }
    pose.objects.push_back(object);
  }
  return pose;
}

cv::Mat ReadMvYcbDepth(const std::string& path,
                       const geometry::PinholeCamera& camera,
                       double units_per_metre) {
  return CorrectMvYcbDepth(ReadUint16Png(path), path, camera, units_per_metre);
}

MvYcbDataset::MvYcbDataset(std::string root) : root_(std::move(root)) {
  std::error_code error;
  SYMFM6D_CHECK(fs::is_directory(fs::path(root_) / "data", error), "MV-YCB root '", root_,
                "' has no data/ folder");
  classes_ =
      ReadMvYcbClasses((fs::path(root_) / "dataset_config" / "classes_with_numbers.txt").string());
}

std::string MvYcbDataset::SequenceDir(int sequence) const {
  return (fs::path(root_) / "data" / core::FormatInt("sequence%09d", sequence)).string();
}
std::string MvYcbDataset::ColorPath(int sequence, int frame) const {
  return (fs::path(SequenceDir(sequence)) / "images" / core::FormatInt("frame%04d.jpg", frame))
      .string();
}
std::string MvYcbDataset::DepthPath(int sequence, int frame) const {
  return (fs::path(SequenceDir(sequence)) / "depth" / core::FormatInt("depth%04d.png", frame))
      .string();
}
std::string MvYcbDataset::SegmentPath(int sequence, int frame) const {
  return (fs::path(SequenceDir(sequence)) / "segment" / core::FormatInt("segment%04d.png", frame))
      .string();
}
std::string MvYcbDataset::PosePath(int sequence, int frame) const {
  return (fs::path(SequenceDir(sequence)) / "poses" / core::FormatInt("pose%04d.yaml", frame))
      .string();
}

MvYcbFrame MvYcbDataset::ReadFrame(int sequence, int frame) const {
  MvYcbFrame view;
  view.sequence = sequence;
  view.frame = frame;
  view.camera = SymMovCamCamera();
  view.pose = ReadMvYcbPose(PosePath(sequence, frame), classes_);
  view.color = ReadColor(ColorPath(sequence, frame));
  view.label = ReadLabelPng(SegmentPath(sequence, frame));
  const cv::Mat raw_depth = ReadUint16Png(DepthPath(sequence, frame));
  CheckSameSize({{ColorPath(sequence, frame), &view.color},
                 {DepthPath(sequence, frame), &raw_depth},
                 {SegmentPath(sequence, frame), &view.label}},
                view.camera.width, view.camera.height);
  view.depth = CorrectMvYcbDepth(raw_depth, DepthPath(sequence, frame), view.camera,
                                 kMvYcbDepthUnitsPerMetre);
  return view;
}

std::vector<int> MvYcbDataset::ReadSplit(const std::string& split) const {
  const std::string path = (fs::path(root_) / "image_sets" / (split + ".txt")).string();
  std::vector<int> ids;
  int line_number = 0;
  for (const std::string& line : ReadNonEmptyLines(path)) {
    ++line_number;
    size_t end = line.size();
    while (end > 0 && line[end - 1] == '/') --end;
    size_t begin = end;
    while (begin > 0 && std::isdigit(static_cast<unsigned char>(line[begin - 1]))) --begin;
    SYMFM6D_CHECK(begin < end && end - begin <= 9, "split file '", path, "' entry ", line_number,
                  ": '", line, "' names no sequence number");
    ids.push_back(std::stoi(line.substr(begin, end - begin)));
  }
  return ids;
}

std::vector<int> MvYcbDefaultSplit(bool train, int num_sequences, double train_fraction) {
  SYMFM6D_CHECK(num_sequences >= 0 && train_fraction >= 0 && train_fraction <= 1,
                "MvYcbDefaultSplit: bad arguments ", num_sequences, ", ", train_fraction);
  const int num_train = static_cast<int>(std::floor(train_fraction * num_sequences));
  std::vector<int> ids;
  for (int i = train ? 0 : num_train; i < (train ? num_train : num_sequences); ++i) {
    ids.push_back(i);
  }
  return ids;
}

std::vector<std::vector<int>> MvYcbViewGroups(int num_views, int num_groups, int first_frame) {
  SYMFM6D_CHECK(num_views >= 1, "MvYcbViewGroups: need at least one view, got ", num_views);
  SYMFM6D_CHECK(num_groups >= 1, "MvYcbViewGroups: need at least one group, got ", num_groups);
  std::vector<std::vector<int>> groups;
  for (int k = 0; k < num_groups; ++k) {
    std::vector<int> group;
    for (int i = 0; i < num_views; ++i) group.push_back(first_frame + (i + k) % num_views);
    groups.push_back(group);
  }
  return groups;
}

std::vector<geometry::Rigid3d> MvYcbCam0FromCams(const std::vector<MvYcbPose>& poses) {
  SYMFM6D_CHECK(!poses.empty(), "MvYcbCam0FromCams: no views");
  std::vector<geometry::Rigid3d> world_from_cams;
  for (const MvYcbPose& pose : poses) world_from_cams.push_back(pose.world_from_cam);
  return geometry::Cam0FromCams(world_from_cams);
}

}  // namespace symfm6d::io
