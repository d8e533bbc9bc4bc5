// Paired comparison of two arms of an experiment (A: the baseline, B: the variant), each
// evaluated with the same seeds on one common list of ground-truth objects (instances.h): the
// difference B − A of the VOCap AUC, its bootstrap confidence interval over instances, and the
// spread over seeds.
//
// Pairing: seed s of A and seed s of B share initialisation and data order; every arm and seed
// lists exactly the same instance keys (a miss is an infinite error, not a missing row). The
// bootstrap resamples instances with replacement, the same resample for every seed and both arms,
// and takes the mean over seeds of AUC_B − AUC_A on each resample.
//
// Decision rule (stated in every report): B differs from A when the confidence interval of the
// mean difference excludes 0 and every seed's difference has the sign of the mean; otherwise no
// effect is claimed.
#pragma once

#include "symfm6d/eval/instances.h"

#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::eval {

struct PairedOptions {
  int resamples = 2000;
  double confidence = 0.95;
  uint64_t seed = 1;             ///< Of the bootstrap.
  double max_threshold_m = 0.1;  ///< AUC range.
  void Check() const;
};

/// One metric on one subset of the instances.
struct PairedDifference {
  std::string subset;  ///< "all", "symmetric" or "non-symmetric".
  std::string metric;  ///< "ADD-S AUC" or "ADD(-S) AUC".
  int64_t instances = 0;
  std::vector<double> a_per_seed, b_per_seed, difference_per_seed;  ///< AUC in percent.
  double a_mean = 0, b_mean = 0;
  double difference = 0;           ///< Mean over seeds of B − A.
  double ci_low = 0, ci_high = 0;  ///< Percentile bootstrap interval of `difference`.
  double seed_sd = 0;              ///< Standard deviation of difference_per_seed (0 for one seed).
  bool significant = false;        ///< The decision rule above.
};

/// `a[s]` and `b[s]`: the instances of seed s in each arm (at least one seed, as many in B as in
/// A). Throws core::Error naming the arm, the seed and the first differing key when the instance
/// lists differ (order does not matter). Subsets without instances are left out.
std::vector<PairedDifference> ComparePaired(const std::vector<std::vector<InstanceRecord>>& a,
                                            const std::vector<std::vector<InstanceRecord>>& b,
                                            const PairedOptions& options = {});

/// The decision rule in one sentence, for reports.
const char* PairedDecisionRule();

}  // namespace symfm6d::eval
