#include "symfm6d/io/ycb.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/depth.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/io/text_io.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace symfm6d::io {
namespace {

bool AllDigits(const std::string& text, size_t begin, size_t count) {
  if (begin + count > text.size()) return false;
  for (size_t i = begin; i < begin + count; ++i) {
    if (!std::isdigit(static_cast<unsigned char>(text[i]))) return false;
  }
  return true;
}

// "data/XXXX/YYYYYY" or "data_syn/NNNNNN" (digits of any length >= 1 for the frame number).
bool IsYcbItem(const std::string& item) {
  if (item.rfind("data_syn/", 0) == 0) {
    return item.size() > 9 && AllDigits(item, 9, item.size() - 9);
  }
  return item.size() > 10 && item.rfind("data/", 0) == 0 && AllDigits(item, 5, 4) &&
         item[9] == '/' && AllDigits(item, 10, item.size() - 10);
}

}  // namespace

std::string YcbItemPrefix(const std::string& root, const std::string& item) {
  return (std::filesystem::path(root) / item).string();
}

YcbFrame ReadYcbFrame(const std::string& root,
                      const std::string& item,
                      const YcbReadOptions& options) {
  SYMFM6D_CHECK(IsYcbItem(item), "YCB-Video item '", item,
                "' is neither data/XXXX/YYYYYY nor data_syn/NNNNNN");
  const std::string prefix = YcbItemPrefix(root, item);
  YcbFrame frame;
  frame.item = item;
  frame.meta = ReadYcbMeta(prefix + "-meta.mat");
  frame.color = ReadColor(prefix + "-color.png");
  frame.depth = ReadDepthPng(prefix + "-depth.png", 1.0 / frame.meta.factor_depth);
  frame.label = ReadLabelPng(prefix + "-label.png");
  CheckSameSize({{prefix + "-color.png", &frame.color},
                 {prefix + "-depth.png", &frame.depth},
                 {prefix + "-label.png", &frame.label}});
  // The reference always uses K1/K2 by video number; by default the meta's intrinsic_matrix wins
  // when present (identical in the released data), see YcbCameraSource.
  if (options.num_classes > 0) {
    for (size_t k = 0; k < frame.meta.cls_indexes.size(); ++k) {
      SYMFM6D_CHECK(frame.meta.cls_indexes[k] <= options.num_classes, "meta file '", prefix,
                    "-meta.mat': cls_indexes entry ", k, " is ", frame.meta.cls_indexes[k],
                    ", an unknown class (there are ", options.num_classes, ")");
    }
    double max_label = 0;
    cv::minMaxLoc(frame.label, nullptr, &max_label);
    SYMFM6D_CHECK(max_label <= options.num_classes, "label image '", prefix, "-label.png' holds ",
                  "class id ", max_label, ", an unknown class (there are ", options.num_classes,
                  ")");
  }
  if (options.camera_source == YcbCameraSource::kMetaIfPresent && frame.meta.camera) {
    frame.camera = *frame.meta.camera;
  } else {
    frame.camera = geometry::YcbCameraForItem(item);
  }
  frame.camera.width = frame.color.cols;
  frame.camera.height = frame.color.rows;
  return frame;
}

std::vector<geometry::Rigid3d> YcbCam0FromCams(const std::vector<YcbFrame>& views) {
  SYMFM6D_CHECK(!views.empty(), "YcbCam0FromCams: no views");
  std::vector<geometry::Rigid3d> world_from_cams;
  for (const YcbFrame& view : views) {
    SYMFM6D_CHECK(view.meta.cam_from_world.has_value(), "YCB-Video item '", view.item,
                  "': meta.mat has no rotation_translation_matrix, so it cannot join a multi-view "
                  "group");
    world_from_cams.push_back(view.meta.cam_from_world->Inverse());
  }
  return geometry::Cam0FromCams(world_from_cams);
}

std::vector<std::string> ListYcbFolderItems(const std::string& root, const std::string& folder) {
  std::vector<std::string> items;
  const std::filesystem::path dir = std::filesystem::path(root) / folder;
  std::error_code error;
  if (!std::filesystem::is_directory(dir, error)) return items;
  const std::string suffix = "-meta.mat";
  for (const std::filesystem::directory_entry& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    const std::string frame = name.substr(0, name.size() - suffix.size());
    if (frame.size() <= 9 && AllDigits(frame, 0, frame.size()))
      items.push_back(folder + "/" + frame);
  }
  std::sort(items.begin(), items.end());
  return items;
}

std::vector<std::string> ReadYcbItemList(const std::string& path) {
  std::vector<std::string> items = ReadNonEmptyLines(path);
  for (size_t i = 0; i < items.size(); ++i) {
    SYMFM6D_CHECK(IsYcbItem(items[i]), "list '", path, "' entry ", i + 1, ": '", items[i],
                  "' is neither data/XXXX/YYYYYY nor data_syn/NNNNNN");
  }
  return items;
}

std::vector<std::string> ReadYcbKeyframes(const std::string& path) {
  std::vector<std::string> items = ReadNonEmptyLines(path);
  for (size_t i = 0; i < items.size(); ++i) {
    const std::string& line = items[i];
    SYMFM6D_CHECK(line.size() > 5 && AllDigits(line, 0, 4) && line[4] == '/' &&
                      AllDigits(line, 5, line.size() - 5),
                  "keyframe list '", path, "' entry ", i + 1, ": '", line,
                  "' is not of the form XXXX/YYYYYY");
    items[i] = "data/" + line;
  }
  return items;
}

std::vector<std::string> ReadYcbClasses(const std::string& path) {
  std::vector<std::string> names = ReadNonEmptyLines(path);
  SYMFM6D_CHECK(!names.empty(), "class list '", path, "' is empty");
  return names;
}

Eigen::Matrix3Xd ReadXyzPoints(const std::string& path) {
  return ReadNumberTable(path, 3).transpose();
}

Eigen::Matrix3Xd ReadKeypoints(const std::string& path, int expected_count) {
  return ReadNumberTable(path, 3, expected_count).transpose();
}

Eigen::Vector3d ReadCenterFromCorners(const std::string& path) {
  return ReadNumberTable(path, 3, 8).colwise().mean().transpose();
}

}  // namespace symfm6d::io
