// MV-YCB SymMovCam, SyMFM6D's synthetic multi-view set (docs/method.md §2, §7):
//   ROOT/data/sequence{%09d}/images/frame{%04d}.jpg
//                           /depth/depth{%04d}.png      uint16, metres = raw / 65536, then the
//                                                       "reverse correction" (below)
//                           /segment/segment{%04d}.png  class id per pixel, 0 = background
//                           /poses/pose{%04d}.yaml      `cam` 4×4 and one `<name>.NNN` per object
//   ROOT/image_sets/{train,val}.txt, ROOT/dataset_config/classes_with_numbers.txt
// Frames are numbered from 0050. Camera: fx = fy = 497.7778, cx = 320, cy = 240, 640×480.
//
// Poses (the reference's conventions, converted here to symfm6d's OpenCV frames):
// - `cam` is the Blender camera's camera→world matrix (Blender camera axes: x right, y up,
//   looking along −z). Negating its columns 1 and 2 gives world_from_cam in OpenCV axes; its
//   inverse is the reference's world→camera "cam_pose".
// - An object's `matrix`: the top 3 rows with row 1 negated are used as the object→camera pose.
//   ASSUMPTION (not stated by the reference notes): the result is cam_from_obj in OpenCV axes, in
//   metres, and is a proper rotation; a result with det −1 is reported as malformed.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace symfm6d::io {

/// The SymMovCam colour/depth camera (docs/method.md §2).
geometry::PinholeCamera SymMovCamCamera();

/// Raw SymMovCam depth PNG units per metre (before the reverse correction).
inline constexpr double kMvYcbDepthUnitsPerMetre = 65536.0;

/// The reference's first frame number of every sequence.
inline constexpr int kMvYcbFirstFrame = 50;

/// dataset_config/classes_with_numbers.txt: one class per line, e.g. "002_master_chef_can";
/// ASSUMPTION: class id = line number (1-based), as YCB-Video's classes.txt (the segment PNG
/// holds these ids). Objects in the pose files are named without the "NNN_" prefix.
struct MvYcbClasses {
  std::vector<std::string> names;  ///< Lines as written, names[id − 1].

  /// The id of `name`, given with or without its "NNN_" prefix; 0 when unknown.
  int IdOf(const std::string& name) const;
  /// `name` without a leading "digits_" prefix ("002_master_chef_can" → "master_chef_can").
  static std::string ShortName(const std::string& name);
};
MvYcbClasses ReadMvYcbClasses(const std::string& path);

struct MvYcbObject {
  std::string key;                 ///< The yaml key, e.g. "master_chef_can.001".
  std::string name;                ///< The key without its ".NNN" suffix, e.g. "master_chef_can".
  int cls_id = 0;                  ///< 1-based class id (MvYcbClasses).
  geometry::Rigid3d cam_from_obj;  ///< Metres, OpenCV camera axes.
  bool in_frame = true;            ///< The yaml's in_frame (read; unused by the reference).
};

/// One pose{NNNN}.yaml.
struct MvYcbPose {
  geometry::Rigid3d world_from_cam;  ///< OpenCV camera axes, metres.
  std::vector<MvYcbObject> objects;  ///< In the file's key order.
};

/// Reads a pose yaml. Matrices may be written as 4 rows of 4 numbers or as 16 row-major numbers.
/// Every top-level key other than `cam` whose value is a map is an object and must have a
/// `matrix`; scalar or list entries other than `cam` are ignored. Throws core::Error naming the
/// file and the key on invalid YAML, a missing `cam` or `matrix`, a wrong shape, a non-rigid
/// transform or an object name not in `classes`.
MvYcbPose ReadMvYcbPose(const std::string& path, const MvYcbClasses& classes);

/// Reads a SymMovCam depth PNG (uint16) to CV_32FC1 metres: d = raw / units_per_metre, then the
/// reference's "reverse correction" d / cos(arctan(r / f)) with r the distance in pixels of the
/// integer pixel (u, v) from the principal point and f = camera.fx. 0 stays 0. Throws as
/// ReadDepthPng, and when the image size differs from the camera's.
cv::Mat ReadMvYcbDepth(const std::string& path,
                       const geometry::PinholeCamera& camera,
                       double units_per_metre = kMvYcbDepthUnitsPerMetre);

/// One view of a sequence.
struct MvYcbFrame {
  int sequence = 0;
  int frame = 0;
  cv::Mat color;  ///< CV_8UC3 RGB.
  cv::Mat depth;  ///< CV_32FC1 metres, corrected (ReadMvYcbDepth), 0 = missing.
  cv::Mat label;  ///< Segment PNG, CV_8UC1 or CV_16UC1 class ids.
  geometry::PinholeCamera camera;
  MvYcbPose pose;
};

class MvYcbDataset {
 public:
  /// Reads ROOT/dataset_config/classes_with_numbers.txt; throws when ROOT/data is not a folder.
  explicit MvYcbDataset(std::string root);

  const std::string& root() const { return root_; }
  const MvYcbClasses& classes() const { return classes_; }
  std::string SequenceDir(int sequence) const;  ///< ROOT/data/sequence%09d
  std::string ColorPath(int sequence, int frame) const;
  std::string DepthPath(int sequence, int frame) const;
  std::string SegmentPath(int sequence, int frame) const;
  std::string PosePath(int sequence, int frame) const;

  /// Reads every file of one view; checks the image sizes against each other and the camera.
  MvYcbFrame ReadFrame(int sequence, int frame) const;

  /// Sequence ids of image_sets/{split}.txt. ASSUMPTION: each line names a sequence by its number,
  /// optionally as "sequence000000012" or a path ending in it; the trailing digits are the id.
  std::vector<int> ReadSplit(const std::string& split) const;

 private:
  std::string root_;
  MvYcbClasses classes_;
};

/// The reference's split by sequence id: train = [0, floor(fraction · n)), val = the rest
/// (n = 8333, fraction 0.9: train 0–7498, val 7499–8332).
std::vector<int> MvYcbDefaultSplit(bool train,
                                   int num_sequences = 8333,
                                   double train_fraction = 0.9);

/// The reference's view groups of one sequence: frames first..first+n−1 and their cyclic
/// rotations by 1..num_groups−1 to the left (default 3 groups: [50 51 52], [51 52 50],
/// [52 50 51] for n = 3). Rotation k uses k mod n.
std::vector<std::vector<int>> MvYcbViewGroups(int num_views,
                                              int num_groups = 3,
                                              int first_frame = kMvYcbFirstFrame);

/// cam0_from_camv for the views of one group (poses[0] is view 0).
std::vector<geometry::Rigid3d> MvYcbCam0FromCams(const std::vector<MvYcbPose>& poses);

}  // namespace symfm6d::io
