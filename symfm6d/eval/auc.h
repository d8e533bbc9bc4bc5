// YCB-Video accuracy curves (formats_metrics.md §3.2): the PoseCNN/FFB6D VOCap AUC, the "<2cm"
// accuracy, and a per-class / pooled summary of ADD-S and ADD(-S).
//
// Errors are per ground-truth instance, in metres for YCB-Video (any unit consistent with the
// thresholds otherwise). +inf marks a missed object (no estimate of its class); it counts in the
// denominator. NaN or a negative error is bad input and throws symfm6d::core::Error naming the
// index.
#pragma once

#include "symfm6d/eval/pose_error.h"

#include <map>
#include <vector>

namespace symfm6d::eval {

/// VOCap AUC in percent (0..100), as the YCB-Video toolbox's plot_accuracy_keyframe.m and FFB6D
/// basic_utils.VOCap / cal_auc: errors > max_threshold become inf; the errors are sorted; the
/// accuracy of the k-th is k/n with n counting the inf ones; the curve
/// mrec = [0, finite errors..., max_threshold], mpre = [0, their accuracies..., last accuracy]
/// is integrated with the right-endpoint value, skipping zero-width steps, divided by
/// max_threshold and multiplied by 100. All errors inf → 0. Empty `errors` throws.
/// `max_threshold` > 0 (0.1 m for YCB-Video). Computed in double; FFB6D accumulates the
/// accuracies in float32, so its values differ by about 1e-8 relative (TV1: 54.0000019968).
double YcbAuc(std::vector<double> errors, double max_threshold = 0.1);

/// "<2cm" accuracy in percent: 100·#{e < threshold}/n (strict <, n counting inf), after errors
/// > max_threshold are set to inf as for the AUC (DenseFusion plot_accuracy_keyframe.m). Empty
/// `errors` throws.
double AccuracyBelow(const std::vector<double>& errors,
                     double threshold = 0.02,
                     double max_threshold = 0.1);

/// The errors of one ground-truth instance (metres): ADD and ADD-S; inf when missed.
struct InstanceErrors {
  int class_id = 0;
  double add = 0;
  double adds = 0;
};

/// One row of the YCB-Video table, all in percent.
struct MetricRow {
  double adds_auc = 0;           ///< ADD-S AUC.
  double add_or_adds_auc = 0;    ///< ADD(-S) AUC: ADD-S for symmetric classes, else ADD.
  double adds_below = 0;         ///< ADD-S < accuracy_threshold (2 cm by default).
  double add_or_adds_below = 0;  ///< ADD(-S) < accuracy_threshold.
  int num_instances = 0;         ///< Instances in the row (for the mean row: in all classes).
};

/// Per-class rows, the pooled row "All" (every instance in one curve, as PoseCNN's "ALL" and
/// FFB6D's "All object (following PoseCNN)"), and the mean of the per-class rows (FFB6D's
/// "Average of all object").
struct MetricSummary {
  std::map<int, MetricRow> per_class;  ///< Keyed by class id; only classes with instances.
  MetricRow all;
  MetricRow mean_over_classes;
};

/// Builds the MetricSummary of `instances` (non-empty; NaN add/adds throws naming the instance
/// index; inf allowed). `symmetric_class_ids` picks ADD-S for ADD(-S) (YCB default
/// {13, 16, 19, 20, 21}). `max_threshold` is the AUC range (0.1 m), `accuracy_threshold` the
/// "<2cm" threshold (0.02 m).
MetricSummary SummarizeMetrics(const std::vector<InstanceErrors>& instances,
                               const std::vector<int>& symmetric_class_ids = YcbSymmetricClassIds(),
                               double max_threshold = 0.1,
                               double accuracy_threshold = 0.02);

}  // namespace symfm6d::eval
