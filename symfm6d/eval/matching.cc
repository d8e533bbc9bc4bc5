#include "symfm6d/eval/matching.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace symfm6d::eval {

Matching ParseMatching(const std::string& name, const std::string& what) {
  for (Matching m : {Matching::kBop, Matching::kYcbVideo, Matching::kOptimisticLowestError}) {
    if (name == MatchingName(m)) return m;
  }
  SYMFM6D_THROW(what, ": unknown matching '", name,
                "' (choose bop, ycbv or optimistic-lowest-error)");
}

const char* MatchingName(Matching matching) {
  switch (matching) {
    case Matching::kBop:
      return "bop";
    case Matching::kYcbVideo:
      return "ycbv";
    case Matching::kOptimisticLowestError:
      return "optimistic-lowest-error";
  }
  return "?";
}

const char* MatchingDescription(Matching matching) {
  switch (matching) {
    case Matching::kBop:
      return "bop_toolkit's: per image and object the n highest-scoring estimates (n = annotated "
             "instances), each matched in score order to the instance of lowest ADD-S";
    case Matching::kYcbVideo:
      return "the YCB-Video toolbox's: per image the highest-scoring estimate of each class";
    case Matching::kOptimisticLowestError:
      return "optimistic: each instance takes the estimate of its class with the lowest ADD-S, "
             "whatever its score (best of N guesses)";
  }
  return "?";
}

std::vector<InstanceMatch> MatchImage(const std::vector<GroundTruthInstance>& gts,
                                      const std::vector<PoseCandidate>& candidates,
                                      const std::map<int, const AddSEvaluator*>& evaluators,
                                      Matching matching) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<InstanceMatch> matches(gts.size());
  for (InstanceMatch& m : matches) m.add = m.adds = kInf;
  for (size_t k = 0; k < candidates.size(); ++k) {
    SYMFM6D_CHECK(std::isfinite(candidates[k].score), "MatchImage: estimate ", k, " of class ",
                  candidates[k].class_id, " has score ", candidates[k].score);
  }
  std::map<int, std::vector<size_t>> gts_of_class, candidates_of_class;
  for (size_t g = 0; g < gts.size(); ++g) {
    const auto it = evaluators.find(gts[g].class_id);
    SYMFM6D_CHECK(it != evaluators.end() && it->second != nullptr, "MatchImage: ground truth ", g,
                  " has class ", gts[g].class_id, ", which has no model points");
    gts_of_class[gts[g].class_id].push_back(g);
  }
  for (size_t k = 0; k < candidates.size(); ++k) {
    candidates_of_class[candidates[k].class_id].push_back(k);
  }
  for (const auto& [class_id, gt_list] : gts_of_class) {
    const auto found = candidates_of_class.find(class_id);
    if (found == candidates_of_class.end()) continue;
    std::vector<size_t> order = found->second;
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return candidates[a].score > candidates[b].score; });
    const AddSEvaluator& evaluator = *evaluators.at(class_id);
    // ADD-S of every (instance, candidate) pair of the class.
    std::vector<std::vector<double>> error(gt_list.size(), std::vector<double>(order.size()));
    for (size_t g = 0; g < gt_list.size(); ++g) {
      for (size_t c = 0; c < order.size(); ++c) {
        error[g][c] =
            evaluator.AddS(candidates[order[c]].cam_from_obj, gts[gt_list[g]].cam_from_obj);
      }
    }
    auto assign = [&](size_t g, size_t c) {
      InstanceMatch& m = matches[gt_list[g]];
      m.index = static_cast<int>(order[c]);
      m.adds = error[g][c];
      m.add = Add(evaluator.model_points(), candidates[order[c]].cam_from_obj,
                  gts[gt_list[g]].cam_from_obj);
    };
    if (matching == Matching::kOptimisticLowestError) {
      std::vector<bool> used(order.size(), false);
      for (size_t g = 0; g < gt_list.size(); ++g) {
        int best = -1;
        for (size_t c = 0; c < order.size(); ++c) {
          // Lowest error; on ties the candidate that comes first in the input.
          if (used[c]) continue;
          if (best < 0 || error[g][c] < error[g][static_cast<size_t>(best)] ||
              (error[g][c] == error[g][static_cast<size_t>(best)] &&
               order[c] < order[static_cast<size_t>(best)])) {
            best = static_cast<int>(c);
          }
        }
        if (best < 0) continue;
        used[static_cast<size_t>(best)] = true;
        assign(g, static_cast<size_t>(best));
      }
      continue;
    }
    const size_t kept =
        std::min(order.size(), matching == Matching::kYcbVideo ? 1 : gt_list.size());
    std::vector<bool> matched(gt_list.size(), false);
    for (size_t c = 0; c < kept; ++c) {
      int best = -1;
      for (size_t g = 0; g < gt_list.size(); ++g) {
        if (matched[g]) continue;
        if (best < 0 || error[g][c] < error[static_cast<size_t>(best)][c]) {
          best = static_cast<int>(g);
        }
      }
      if (best < 0) break;
      matched[static_cast<size_t>(best)] = true;
      assign(static_cast<size_t>(best), c);
    }
  }
  return matches;
}

}  // namespace symfm6d::eval
