// YCB-Video `-meta.mat` files (MAT v5, read and written with matio).
//
// Fields (formats_metrics.md §4, §6): factor_depth (1×1, raw depth units per metre), cls_indexes
// (N×1, 1-based class ids, any numeric class), poses (3×4×N object→camera [R|t] in metres; a
// file with one object stores 3×4), intrinsic_matrix (3×3), rotation_translation_matrix (3×4,
// world→camera), center (N×2 pixel (x, y) of each model origin). Other fields (vertmap, ...) are
// ignored. Arrays are column-major: element (i, j, k) is at i + j·d0 + k·d0·d1.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace symfm6d::io {

struct YcbMeta {
  /// Raw depth PNG units per metre (10000 in YCB-Video: raw 7500 → 0.75 m).
  double factor_depth = 10000.0;
  /// 1-based class id of each object (line number in classes.txt).
  std::vector<int> cls_indexes;
  /// Object → camera pose of each object, metres, same order as cls_indexes.
  std::vector<geometry::Rigid3d> cam_from_obj;
  /// intrinsic_matrix as a camera (640×480, the YCB-Video image size), when the file has it.
  std::optional<geometry::PinholeCamera> camera;
  /// rotation_translation_matrix: world → camera, metres, when the file has it.
  std::optional<geometry::Rigid3d> cam_from_world;
  /// center: 2×N pixel (x, y) projections of the model origins, when the file has it.
  std::optional<Eigen::Matrix2Xd> center;

  int num_objects() const { return static_cast<int>(cls_indexes.size()); }
};

/// Reads a `-meta.mat`. factor_depth, cls_indexes and poses are required; intrinsic_matrix,
/// rotation_translation_matrix and center are optional. Throws core::Error naming the file and the
/// field when the file cannot be opened or a field is missing, not numeric, of the wrong shape,
/// not finite, a class id is not a positive integer, the object counts disagree, or a rotation is
/// not orthonormal with det +1.
YcbMeta ReadYcbMeta(const std::string& path);

/// The MATLAB class a numeric field is stored as by WriteYcbMeta.
enum class MatClass { kDouble, kSingle, kUint8, kUint16, kInt32 };

struct YcbMetaWriteOptions {
  MatClass cls_indexes_class = MatClass::kDouble;
  MatClass factor_depth_class = MatClass::kDouble;
  bool compress = false;  ///< zlib-compressed variables (MAT v5 supports both).
};

/// Writes a MAT v5 `-meta.mat` readable by ReadYcbMeta and by scipy.io.loadmat: poses as 3×4×N,
/// or 3×4 (rank 2) when N = 1 as MATLAB saves it; cls_indexes N×1; optional fields only when set.
/// Throws naming the file when it cannot be written or the object counts disagree.
void WriteYcbMeta(const std::string& path,
                  const YcbMeta& meta,
                  const YcbMetaWriteOptions& options = {});

}  // namespace symfm6d::io
