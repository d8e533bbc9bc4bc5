// Human- and machine-readable outputs of a YCB-Video style evaluation (auc.h's MetricSummary):
// a Markdown table, a CSV file, a JSON object, and the accuracy-threshold curve behind the AUC.
//
// All metric values are in percent, as in MetricSummary. Rows are the classes in increasing id
// order, then "All (pooled)" (every instance in one curve) and "Mean over classes".
#pragma once

#include "symfm6d/eval/auc.h"

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace symfm6d::eval {

/// Name of the pooled row in every output.
inline constexpr const char* kPooledRowName = "All (pooled)";
/// Name of the mean-over-classes row in every output.
inline constexpr const char* kMeanRowName = "Mean over classes";

/// A Markdown table
///   | class | instances | ADD-S AUC | ADD(-S) AUC | ADD-S <2cm | ADD(-S) <2cm |
/// with one row per class of `summary.per_class` (its name from `class_names`, else the id as a
/// number; a `*` after the name of a class in `symmetric_class_ids`), then the pooled and the mean
/// rows; values with 2 decimals. '|' in names is escaped. When a symmetric class is present, a
/// line after the table explains the star. Ends with a newline.
std::string MetricsMarkdown(const MetricSummary& summary,
                            const std::map<int, std::string>& class_names,
                            const std::vector<int>& symmetric_class_ids);

/// The same rows as CSV with the header
///   class_id,name,symmetric,instances,adds_auc,add_s_auc,adds_below_2cm,add_s_below_2cm
/// class_id is the id, or "all" / "mean" for the pooled and mean rows; symmetric is 1 or 0 (empty
/// for the pooled and mean rows); values are shortest round-trip decimals (lossless). Names with
/// ',', '"' or a line break are quoted (RFC 4180). Lines end with '\n'.
std::string MetricsCsv(const MetricSummary& summary,
                       const std::map<int, std::string>& class_names,
                       const std::vector<int>& symmetric_class_ids);

/// The same content as JSON:
///   {"classes": [{"class_id", "name", "symmetric", "instances", "adds_auc", "add_s_auc",
///                 "adds_below_2cm", "add_s_below_2cm"}, ...],
///    "all": {"name", "instances", "adds_auc", ...}, "mean_over_classes": {...}}
nlohmann::json MetricsJson(const MetricSummary& summary,
                           const std::map<int, std::string>& class_names,
                           const std::vector<int>& symmetric_class_ids);

/// Reads back what MetricsJson wrote (names and symmetry are dropped). Throws core::Error naming
/// the missing or mistyped key.
MetricSummary MetricSummaryFromJson(const nlohmann::json& json);

/// The accuracy curve of the VOCap AUC (YcbAuc): `samples` (>= 2) thresholds evenly spaced over
/// [0, max_threshold], each with 100·#{e <= t}/n, where errors > max_threshold count as missed
/// (inf) and n counts every error. This is the curve that YcbAuc integrates: the trapezoid area
/// under it divided by max_threshold is YcbAuc up to the sampling step and one 1/n step (YcbAuc
/// takes each step's right-endpoint value). It equals AccuracyBelow(errors, t, max_threshold)
/// except for errors exactly equal to t (AccuracyBelow counts e < t). Input is checked as for
/// YcbAuc: empty errors, NaN or negative errors, or max_threshold not finite and > 0 throw.
std::vector<std::pair<double, double>> AccuracyCurve(std::vector<double> errors,
                                                     double max_threshold = 0.1,
                                                     int samples = 101);

}  // namespace symfm6d::eval
