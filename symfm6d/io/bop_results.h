// BOP results files for bop_toolkit's eval_bop19_pose.py (formats_metrics.md §1, "Results file";
// bop_toolkit inout.load_bop_results / save_bop_results):
//
//   scene_id,im_id,obj_id,score,R,t,time
//   48,1,1,0.93,0.1 0.2 ... (9 numbers, row-major),12.5 -3.0 800.1 (mm),0.35
//
// Exactly 7 comma-separated fields per line; R is the rotation of cam_from_obj, t its translation
// in millimetres, time the seconds spent on the whole image (negative: not available; BOP then
// reports -1). All estimates of one image must share the same time (within 0.001 s).
// In memory translations are in metres; conversion to and from millimetres happens here.
#pragma once

#include "symfm6d/geometry/rigid3.h"

#include <string>
#include <vector>

namespace symfm6d::io {

/// One pose estimate of a BOP results file.
struct BopResult {
  int scene_id = 0;
  int im_id = 0;
  int obj_id = 0;
  double score = 0;
  geometry::Rigid3d cam_from_obj;  ///< Metres.
  double time_s = -1;              ///< Seconds for the image; negative when not available.
};

/// The header line that every results file written here starts with (and that reading requires).
inline constexpr const char* kBopResultsHeader = "scene_id,im_id,obj_id,score,R,t,time";

/// The CSV text: the header, then one line per result in the given order, '\n' line ends, numbers
/// as shortest round-trip decimals (lossless, as Python's str used by bop_toolkit), t in mm.
/// Throws core::Error naming the result index when a score, pose or time is not finite, an id is
/// negative, or two results of one (scene_id, im_id) have times more than 0.001 s apart (the
/// evaluator rejects such files).
std::string BopResultsCsv(const std::vector<BopResult>& results);

/// Writes BopResultsCsv(results) to `path` atomically (core::WriteFileAtomic; the parent folder
/// must exist). Errors name the path.
void WriteBopResultsCsv(const std::string& path, const std::vector<BopResult>& results);

/// Parses results CSV text; `what` names the source (a file name) in error messages, which also
/// give the 1-based line number. The first non-empty line must be kBopResultsHeader (surrounding
/// whitespace allowed); empty lines are skipped, '\r' line ends allowed, fields may have spaces
/// around them. Throws core::Error on: a missing header, a line without exactly 7 fields, ids that
/// are not integers, values that are not numbers or not finite, R without 9 numbers or not a
/// rotation, t without 3 numbers. Every R is projected onto the nearest rotation; one rounded
/// beyond geometry::kRotationTolerance (up to kStoredRotationTolerance, det > 0) is counted in
/// `repairs` (when given) and in one warning for the file (geometry::RotationFromFile).
std::vector<BopResult> ParseBopResultsCsv(const std::string& text,
                                          const std::string& what,
                                          geometry::RotationRepairs* repairs = nullptr);

/// Reads and parses a results file; errors name `path`.
std::vector<BopResult> ReadBopResultsCsv(const std::string& path,
                                         geometry::RotationRepairs* repairs = nullptr);

}  // namespace symfm6d::io
