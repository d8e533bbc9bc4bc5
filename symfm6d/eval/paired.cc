#include "symfm6d/eval/paired.h"

#include "symfm6d/core/check.h"
#include "symfm6d/eval/auc.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

namespace symfm6d::eval {
namespace {

// Records sorted by key.
std::vector<InstanceRecord> Sorted(std::vector<InstanceRecord> records) {
  std::sort(records.begin(), records.end(),
            [](const InstanceRecord& x, const InstanceRecord& y) { return x.key < y.key; });
  return records;
}

void CheckSameKeys(const std::vector<InstanceRecord>& reference,
                   const std::vector<InstanceRecord>& other,
                   const std::string& what) {
  for (size_t i = 0; i < std::min(reference.size(), other.size()); ++i) {
    SYMFM6D_CHECK(reference[i].key == other[i].key, what, " lists ", other[i].key.ToString(),
                  " where arm A seed 0 lists ", reference[i].key.ToString(),
                  ": both arms must be scored on one common list of objects");
  }
  SYMFM6D_CHECK(reference.size() == other.size(), what, " lists ", other.size(),
                " objects, arm A seed 0 ", reference.size(),
                ": both arms must be scored on one common list of objects");
}

double Quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const size_t low = static_cast<size_t>(std::floor(position));
  const size_t high = std::min(values.size() - 1, low + 1);
  const double t = position - static_cast<double>(low);
  return values[low] * (1 - t) + values[high] * t;
}

}  // namespace

void PairedOptions::Check() const {
  SYMFM6D_CHECK(resamples >= 100, "PairedOptions.resamples must be >= 100, got ", resamples);
  SYMFM6D_CHECK(confidence > 0 && confidence < 1, "PairedOptions.confidence must be in (0, 1)");
  SYMFM6D_CHECK(std::isfinite(max_threshold_m) && max_threshold_m > 0,
                "PairedOptions.max_threshold_m must be > 0");
}

const char* PairedDecisionRule() {
  return "B differs from A when the confidence interval of the mean paired difference excludes 0 "
         "and every seed's difference has the sign of the mean; otherwise no effect is claimed";
}

std::vector<PairedDifference> ComparePaired(const std::vector<std::vector<InstanceRecord>>& a,
                                            const std::vector<std::vector<InstanceRecord>>& b,
                                            const PairedOptions& options) {
  options.Check();
  SYMFM6D_CHECK(!a.empty(), "ComparePaired: arm A has no seed");
  SYMFM6D_CHECK(a.size() == b.size(), "ComparePaired: arm A has ", a.size(), " seeds, arm B ",
                b.size(), " (the arms are paired seed by seed)");
  const size_t seeds = a.size();
  std::vector<std::vector<InstanceRecord>> sa, sb;
  for (size_t s = 0; s < seeds; ++s) {
    sa.push_back(Sorted(a[s]));
    sb.push_back(Sorted(b[s]));
  }
  SYMFM6D_CHECK(!sa[0].empty(), "ComparePaired: arm A seed 0 scores no object");
  for (size_t s = 0; s < seeds; ++s) {
    if (s > 0) CheckSameKeys(sa[0], sa[s], "arm A seed " + std::to_string(s));
    CheckSameKeys(sa[0], sb[s], "arm B seed " + std::to_string(s));
  }
  const std::vector<InstanceRecord>& reference = sa[0];

  std::vector<PairedDifference> out;
  const std::vector<std::string> subsets = {"all", "symmetric", "non-symmetric"};
  for (const std::string& subset : subsets) {
    std::vector<size_t> members;
    for (size_t i = 0; i < reference.size(); ++i) {
      const bool sym = reference[i].symmetric;
      if (subset == "all" || (subset == "symmetric") == sym) members.push_back(i);
    }
    if (members.empty()) continue;
    for (const bool add_or_adds : {false, true}) {
      auto error = [&](const InstanceRecord& r) {
        return add_or_adds ? r.add_or_adds_m() : r.adds_m;
      };
      auto auc = [&](const std::vector<InstanceRecord>& records, const std::vector<size_t>& idx) {
        std::vector<double> errors;
        errors.reserve(idx.size());
        for (size_t i : idx) errors.push_back(error(records[i]));
        return YcbAuc(errors, options.max_threshold_m);
      };
      PairedDifference d;
      d.subset = subset;
      d.metric = add_or_adds ? "ADD(-S) AUC" : "ADD-S AUC";
      d.instances = static_cast<int64_t>(members.size());
      for (size_t s = 0; s < seeds; ++s) {
        d.a_per_seed.push_back(auc(sa[s], members));
        d.b_per_seed.push_back(auc(sb[s], members));
        d.difference_per_seed.push_back(d.b_per_seed.back() - d.a_per_seed.back());
      }
      const double n = static_cast<double>(seeds);
      for (size_t s = 0; s < seeds; ++s) {
        d.a_mean += d.a_per_seed[s] / n;
        d.b_mean += d.b_per_seed[s] / n;
        d.difference += d.difference_per_seed[s] / n;
      }
      if (seeds > 1) {
        double sum = 0;
        for (double x : d.difference_per_seed) sum += (x - d.difference) * (x - d.difference);
        d.seed_sd = std::sqrt(sum / (n - 1));
      }
      // The same resamples for every subset and metric (one generator state per subset/metric).
      std::mt19937_64 rng(options.seed);
      std::uniform_int_distribution<size_t> pick(0, members.size() - 1);
      std::vector<double> boot;
      boot.reserve(static_cast<size_t>(options.resamples));
      std::vector<size_t> resample(members.size());
      for (int r = 0; r < options.resamples; ++r) {
        for (size_t& i : resample) i = members[pick(rng)];
        double mean = 0;
        for (size_t s = 0; s < seeds; ++s)
          mean += (auc(sb[s], resample) - auc(sa[s], resample)) / n;
        boot.push_back(mean);
      }
      const double tail = (1 - options.confidence) / 2;
      d.ci_low = Quantile(boot, tail);
      d.ci_high = Quantile(boot, 1 - tail);
      const bool excludes_zero = d.ci_low > 0 || d.ci_high < 0;
      bool same_sign = true;
      for (double x : d.difference_per_seed) same_sign = same_sign && (x * d.difference > 0);
      d.significant = excludes_zero && same_sign;
      out.push_back(d);
    }
  }
  return out;
}

}  // namespace symfm6d::eval
