// Per-instance errors of one evaluation (symfm6d_eval's instances.csv): what paired comparisons
// of two evaluations read. One row per scored ground-truth object:
//
//   scene_id,im_id,class_id,occurrence,symmetric,add_m,adds_m,kp_err_m,kp_err_nearest_hyp_m
//
// im_id is view 0's image of the sample's group; occurrence numbers the objects of one class in
// the sample (0 first), so (scene_id, im_id, class_id, occurrence) names one object in every
// evaluation of the same groups, with 1 view or 3. Errors are metres; a missed object has "inf"
// errors. kp_err_m is the mean distance of the voted keypoints to the annotated pose's keypoints,
// kp_err_nearest_hyp_m the least such mean over the object's symmetry hypotheses (the identity
// included); "nan" when nothing was voted. Collapsed keypoints (averaged over symmetric poses)
// are far from every hypothesis.
#pragma once

#include <string>
#include <tuple>
#include <vector>

namespace symfm6d::eval {

struct InstanceKey {
  int scene_id = 0;
  int im_id = 0;  ///< View 0's image.
  int class_id = 0;
  int occurrence = 0;
  bool operator<(const InstanceKey& o) const {
    return std::tie(scene_id, im_id, class_id, occurrence) <
           std::tie(o.scene_id, o.im_id, o.class_id, o.occurrence);
  }
  bool operator==(const InstanceKey& o) const { return !(*this < o) && !(o < *this); }
  /// "scene 3 image 6 class 5 (occurrence 0)".
  std::string ToString() const;
};

struct InstanceRecord {
  InstanceKey key;
  bool symmetric = false;
  double add_m = 0, adds_m = 0;                   ///< +inf when missed.
  double kp_err_m = 0, kp_err_nearest_hyp_m = 0;  ///< NaN when nothing was voted.
  /// ADD-S for symmetric objects, ADD for the others.
  double add_or_adds_m() const { return symmetric ? adds_m : add_m; }
};

/// The CSV text (header, then one line per record, shortest round-trip numbers).
std::string InstancesCsv(const std::vector<InstanceRecord>& records);
/// Writes InstancesCsv atomically; the parent folder must exist.
void WriteInstancesCsv(const std::string& path, const std::vector<InstanceRecord>& records);
/// Reads what WriteInstancesCsv wrote. Throws core::Error naming the file and line on a missing
/// or different header, a wrong number of fields, a value that is not a number, a negative or
/// NaN ADD / ADD-S, or a key listed twice.
std::vector<InstanceRecord> ReadInstancesCsv(const std::string& path);

}  // namespace symfm6d::eval
