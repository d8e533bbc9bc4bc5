#include "symfm6d/eval/report.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/text.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>

namespace symfm6d::eval {
namespace {

using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

using core::Lossless;

std::string TwoDecimals(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.2f", value);
  return buffer;
}

std::string ClassName(int class_id, const std::map<int, std::string>& class_names) {
  const auto it = class_names.find(class_id);
  return it != class_names.end() ? it->second : std::to_string(class_id);
}

std::string MarkdownEscape(const std::string& text) {
  std::string escaped;
  for (const char c : text) {
    if (c == '|') escaped += '\\';
    escaped += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return escaped;
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

std::string MarkdownRow(const std::string& name, const MetricRow& row) {
  return "| " + MarkdownEscape(name) + " | " + std::to_string(row.num_instances) + " | " +
         TwoDecimals(row.adds_auc) + " | " + TwoDecimals(row.add_or_adds_auc) + " | " +
         TwoDecimals(row.adds_below) + " | " + TwoDecimals(row.add_or_adds_below) + " |\n";
}

std::string CsvRow(const std::string& id,
                   const std::string& name,
                   const std::string& symmetric,
                   const MetricRow& row) {
  return id + "," + CsvField(name) + "," + symmetric + "," + std::to_string(row.num_instances) +
         "," + Lossless(row.adds_auc) + "," + Lossless(row.add_or_adds_auc) + "," +
         Lossless(row.adds_below) + "," + Lossless(row.add_or_adds_below) + "\n";
}

json RowJson(const std::string& name, const MetricRow& row) {
  return {{"name", name},
          {"instances", row.num_instances},
          {"adds_auc", row.adds_auc},
          {"add_s_auc", row.add_or_adds_auc},
          {"adds_below_2cm", row.adds_below},
          {"add_s_below_2cm", row.add_or_adds_below}};
}

template <typename T>
T Get(const json& object, const char* key, const std::string& where) {
  SYMFM6D_CHECK(object.is_object(), "metrics JSON: ", where, " is not an object");
  const auto it = object.find(key);
  SYMFM6D_CHECK(it != object.end(), "metrics JSON: ", where, " lacks \"", key, "\"");
  if constexpr (std::is_same_v<T, int>) {
    SYMFM6D_CHECK(it->is_number_integer(), "metrics JSON: ", where, ".", key, " is not an integer");
  } else {
    SYMFM6D_CHECK(it->is_number(), "metrics JSON: ", where, ".", key, " is not a number");
  }
  return it->get<T>();
}

MetricRow RowFromJson(const json& object, const std::string& where) {
  MetricRow row;
  row.num_instances = Get<int>(object, "instances", where);
  row.adds_auc = Get<double>(object, "adds_auc", where);
  row.add_or_adds_auc = Get<double>(object, "add_s_auc", where);
  row.adds_below = Get<double>(object, "adds_below_2cm", where);
  row.add_or_adds_below = Get<double>(object, "add_s_below_2cm", where);
  return row;
}

}  // namespace

std::string MetricsMarkdown(const MetricSummary& summary,
                            const std::map<int, std::string>& class_names,
                            const std::vector<int>& symmetric_class_ids) {
  const std::set<int> symmetric(symmetric_class_ids.begin(), symmetric_class_ids.end());
  std::string text =
      "| class | instances | ADD-S AUC | ADD(-S) AUC | ADD-S <2cm | ADD(-S) <2cm |\n"
      "|:--|--:|--:|--:|--:|--:|\n";
  bool any_symmetric = false;
  for (const auto& [class_id, row] : summary.per_class) {
    const bool is_symmetric = symmetric.count(class_id) > 0;
    any_symmetric = any_symmetric || is_symmetric;
    text += MarkdownRow(ClassName(class_id, class_names) + (is_symmetric ? "*" : ""), row);
  }
  text += MarkdownRow(kPooledRowName, summary.all);
  text += MarkdownRow(kMeanRowName, summary.mean_over_classes);
  if (any_symmetric) text += "\n`*` symmetric class: its ADD(-S) is ADD-S.\n";
  return text;
}

std::string MetricsCsv(const MetricSummary& summary,
                       const std::map<int, std::string>& class_names,
                       const std::vector<int>& symmetric_class_ids) {
  const std::set<int> symmetric(symmetric_class_ids.begin(), symmetric_class_ids.end());
  std::string text =
      "class_id,name,symmetric,instances,adds_auc,add_s_auc,adds_below_2cm,add_s_below_2cm\n";
  for (const auto& [class_id, row] : summary.per_class) {
    text += CsvRow(std::to_string(class_id), ClassName(class_id, class_names),
                   symmetric.count(class_id) > 0 ? "1" : "0", row);
  }
  text += CsvRow("all", kPooledRowName, "", summary.all);
  text += CsvRow("mean", kMeanRowName, "", summary.mean_over_classes);
  return text;
}

json MetricsJson(const MetricSummary& summary,
                 const std::map<int, std::string>& class_names,
                 const std::vector<int>& symmetric_class_ids) {
  const std::set<int> symmetric(symmetric_class_ids.begin(), symmetric_class_ids.end());
  json classes = json::array();
  for (const auto& [class_id, row] : summary.per_class) {
    json entry = RowJson(ClassName(class_id, class_names), row);
    entry["class_id"] = class_id;
    entry["symmetric"] = symmetric.count(class_id) > 0;
    classes.push_back(std::move(entry));
  }
  return {{"classes", std::move(classes)},
          {"all", RowJson(kPooledRowName, summary.all)},
          {"mean_over_classes", RowJson(kMeanRowName, summary.mean_over_classes)}};
}

MetricSummary MetricSummaryFromJson(const json& object) {
  SYMFM6D_CHECK(object.is_object(), "metrics JSON is not an object");
  for (const char* key : {"classes", "all", "mean_over_classes"}) {
    SYMFM6D_CHECK(object.contains(key), "metrics JSON lacks \"", key, "\"");
  }
  const json& classes = object.at("classes");
  SYMFM6D_CHECK(classes.is_array(), "metrics JSON: \"classes\" is not an array");
  MetricSummary summary;
  for (size_t i = 0; i < classes.size(); ++i) {
    const std::string where = "classes[" + std::to_string(i) + "]";
    const int class_id = Get<int>(classes[i], "class_id", where);
    SYMFM6D_CHECK(summary.per_class.count(class_id) == 0, "metrics JSON: ", where,
                  " repeats class_id ", class_id);
    summary.per_class[class_id] = RowFromJson(classes[i], where);
  }
  summary.all = RowFromJson(object.at("all"), "all");
  summary.mean_over_classes = RowFromJson(object.at("mean_over_classes"), "mean_over_classes");
  return summary;
}

std::vector<std::pair<double, double>> AccuracyCurve(std::vector<double> errors,
                                                     double max_threshold,
                                                     int samples) {
  SYMFM6D_CHECK(std::isfinite(max_threshold) && max_threshold > 0,
                "AccuracyCurve: max_threshold must be finite and > 0, got ", max_threshold);
  SYMFM6D_CHECK(samples >= 2, "AccuracyCurve: samples must be >= 2, got ", samples);
  SYMFM6D_CHECK(!errors.empty(), "AccuracyCurve: errors is empty");
  for (size_t i = 0; i < errors.size(); ++i) {
    SYMFM6D_CHECK(!std::isnan(errors[i]), "AccuracyCurve: errors[", i, "] is NaN");
    SYMFM6D_CHECK(errors[i] >= 0, "AccuracyCurve: errors[", i, "] = ", errors[i], " is negative");
    if (errors[i] > max_threshold) errors[i] = kInf;
  }
  std::sort(errors.begin(), errors.end());
  const double n = static_cast<double>(errors.size());
  std::vector<std::pair<double, double>> curve;
  curve.reserve(samples);
  for (int i = 0; i < samples; ++i) {
    // The last threshold is exactly max_threshold (no rounding of i·step).
    const double t =
        i + 1 == samples ? max_threshold : max_threshold * static_cast<double>(i) / (samples - 1);
    const auto count = std::upper_bound(errors.begin(), errors.end(), t) - errors.begin();
    curve.emplace_back(t, 100.0 * static_cast<double>(count) / n);
  }
  return curve;
}

}  // namespace symfm6d::eval
