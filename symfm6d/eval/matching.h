// Matching the pose estimates of one image to its ground-truth instances, by the conventions of
// the field's toolboxes (formats_metrics.md §3):
//   bop   bop_toolkit: per object, its n highest-scoring estimates (n = its annotated instances
//         in the image); in decreasing score each takes the unmatched instance of lowest error.
//   ycbv  YCB-Video toolbox: per class the one highest-scoring estimate, then as bop.
//   optimistic-lowest-error  every estimate of the class may be used: each instance, in
//         annotation order, takes the unused estimate of lowest error. Best of N guesses, so
//         optimistic for methods that give several estimates per object.
// The error that matches is ADD-S; the matched pair's ADD is reported with it. Estimates of
// classes without ground truth in the image are false positives, which ADD(-S) does not score.
// Ties in score keep the estimates' order.
#pragma once

#include "symfm6d/eval/pose_error.h"

#include <map>
#include <string>
#include <vector>

namespace symfm6d::eval {

enum class Matching { kBop, kYcbVideo, kOptimisticLowestError };

/// "bop", "ycbv" or "optimistic-lowest-error"; throws core::Error naming `what` and the choices.
Matching ParseMatching(const std::string& name, const std::string& what);
/// The name ParseMatching reads.
const char* MatchingName(Matching matching);
/// One sentence for reports: what the matching does.
const char* MatchingDescription(Matching matching);

/// One estimate a ground-truth instance can be matched to.
struct PoseCandidate {
  int class_id = 0;
  Rigid3d cam_from_obj;
  double score = 1;  ///< Confidence; higher is better. Finite.
};

/// One annotated instance.
struct GroundTruthInstance {
  int class_id = 0;
  Rigid3d cam_from_obj;
};

/// A ground-truth instance's match: the candidate's index (−1 when none) and its ADD and ADD-S.
struct InstanceMatch {
  int index = -1;
  double add = 0;   ///< Infinite when index is −1.
  double adds = 0;  ///< Infinite when index is −1.
};

/// Matches one image: one InstanceMatch per ground-truth instance, in the order of `gts`; each
/// candidate is used at most once. `evaluators` maps every class of `gts` to the ADD-S evaluator
/// of its model (whose points also give ADD); a class of `gts` without one throws, as does a
/// non-finite score. Poses are cam_from_obj in one frame; errors in the points' unit.
std::vector<InstanceMatch> MatchImage(const std::vector<GroundTruthInstance>& gts,
                                      const std::vector<PoseCandidate>& candidates,
                                      const std::map<int, const AddSEvaluator*>& evaluators,
                                      Matching matching);

}  // namespace symfm6d::eval
