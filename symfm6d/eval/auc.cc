#include "symfm6d/eval/auc.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace symfm6d::eval {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void CheckThreshold(double value, const char* function, const char* name) {
  SYMFM6D_CHECK(std::isfinite(value) && value > 0, function, ": ", name,
                " must be finite and > 0, got ", value);
}

// Validates `errors` and sets those > max_threshold to inf (strict >, as `D[D > 0.1] = inf`).
void CheckAndClip(std::vector<double>& errors, double max_threshold, const char* function) {
  SYMFM6D_CHECK(!errors.empty(), function, ": errors is empty");
  for (size_t i = 0; i < errors.size(); ++i) {
    SYMFM6D_CHECK(!std::isnan(errors[i]), function, ": errors[", i, "] is NaN");
    SYMFM6D_CHECK(errors[i] >= 0, function, ": errors[", i, "] = ", errors[i], " is negative");
    if (errors[i] > max_threshold) errors[i] = kInf;
  }
}

}  // namespace

double YcbAuc(std::vector<double> errors, double max_threshold) {
  CheckThreshold(max_threshold, "YcbAuc", "max_threshold");
  CheckAndClip(errors, max_threshold, "YcbAuc");
  std::sort(errors.begin(), errors.end());
  const double n = static_cast<double>(errors.size());
  // mrec = [0, rec..., max], mpre = [0, prec..., prec.back()], rec the finite sorted errors and
  // prec[k] = (k+1)/n their accuracies. Double precision throughout (FFB6D: float32 acc).
  std::vector<double> mrec{0.0};
  std::vector<double> mpre{0.0};
  for (size_t k = 0; k < errors.size() && std::isfinite(errors[k]); ++k) {
    mrec.push_back(errors[k]);
    mpre.push_back(static_cast<double>(k + 1) / n);
  }
  if (mrec.size() == 1) return 0.0;  // Every error is inf (FFB6D and posecnn-pytorch give 0).
  mrec.push_back(max_threshold);
  mpre.push_back(mpre.back());
  for (size_t i = 1; i < mpre.size(); ++i) mpre[i] = std::max(mpre[i], mpre[i - 1]);
  double ap = 0;
  for (size_t i = 1; i < mrec.size(); ++i) {
    if (mrec[i] != mrec[i - 1]) ap += (mrec[i] - mrec[i - 1]) * mpre[i];
  }
  return ap / max_threshold * 100.0;
}

double AccuracyBelow(const std::vector<double>& errors, double threshold, double max_threshold) {
  CheckThreshold(threshold, "AccuracyBelow", "threshold");
  CheckThreshold(max_threshold, "AccuracyBelow", "max_threshold");
  std::vector<double> clipped = errors;
  CheckAndClip(clipped, max_threshold, "AccuracyBelow");
  const auto count = std::count_if(clipped.begin(), clipped.end(),
                                   [threshold](double e) { return e < threshold; });
  return 100.0 * static_cast<double>(count) / static_cast<double>(clipped.size());
}

namespace {

struct RowErrors {
  std::vector<double> adds;
  std::vector<double> add_or_adds;
};

MetricRow MakeRow(const RowErrors& errors, double max_threshold, double accuracy_threshold) {
  MetricRow row;
  row.adds_auc = YcbAuc(errors.adds, max_threshold);
  row.add_or_adds_auc = YcbAuc(errors.add_or_adds, max_threshold);
  row.adds_below = AccuracyBelow(errors.adds, accuracy_threshold, max_threshold);
  row.add_or_adds_below = AccuracyBelow(errors.add_or_adds, accuracy_threshold, max_threshold);
  row.num_instances = static_cast<int>(errors.adds.size());
  return row;
}

}  // namespace

MetricSummary SummarizeMetrics(const std::vector<InstanceErrors>& instances,
                               const std::vector<int>& symmetric_class_ids,
                               double max_threshold,
                               double accuracy_threshold) {
  SYMFM6D_CHECK(!instances.empty(), "SummarizeMetrics: instances is empty");
  CheckThreshold(max_threshold, "SummarizeMetrics", "max_threshold");
  CheckThreshold(accuracy_threshold, "SummarizeMetrics", "accuracy_threshold");
  const AddOrAddS selector{symmetric_class_ids};
  std::map<int, RowErrors> per_class_errors;
  RowErrors all_errors;
  for (size_t i = 0; i < instances.size(); ++i) {
    const InstanceErrors& instance = instances[i];
    SYMFM6D_CHECK(!std::isnan(instance.add) && !std::isnan(instance.adds),
                  "SummarizeMetrics: instance ", i, " (class ", instance.class_id,
                  ") has a NaN error: add = ", instance.add, ", adds = ", instance.adds);
    SYMFM6D_CHECK(instance.add >= 0 && instance.adds >= 0, "SummarizeMetrics: instance ", i,
                  " (class ", instance.class_id, ") has a negative error: add = ", instance.add,
                  ", adds = ", instance.adds);
    const double add_or_adds = selector.Select(instance.class_id, instance.add, instance.adds);
    RowErrors& row = per_class_errors[instance.class_id];
    row.adds.push_back(instance.adds);
    row.add_or_adds.push_back(add_or_adds);
    all_errors.adds.push_back(instance.adds);
    all_errors.add_or_adds.push_back(add_or_adds);
  }

  MetricSummary summary;
  for (const auto& [class_id, errors] : per_class_errors) {
    const MetricRow row = MakeRow(errors, max_threshold, accuracy_threshold);
    summary.per_class[class_id] = row;
    summary.mean_over_classes.adds_auc += row.adds_auc;
    summary.mean_over_classes.add_or_adds_auc += row.add_or_adds_auc;
    summary.mean_over_classes.adds_below += row.adds_below;
    summary.mean_over_classes.add_or_adds_below += row.add_or_adds_below;
    summary.mean_over_classes.num_instances += row.num_instances;
  }
  const double num_classes = static_cast<double>(summary.per_class.size());
  summary.mean_over_classes.adds_auc /= num_classes;
  summary.mean_over_classes.add_or_adds_auc /= num_classes;
  summary.mean_over_classes.adds_below /= num_classes;
  summary.mean_over_classes.add_or_adds_below /= num_classes;
  summary.all = MakeRow(all_errors, max_threshold, accuracy_threshold);
  return summary;
}

}  // namespace symfm6d::eval
