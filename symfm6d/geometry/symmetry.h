// Object symmetries: the exact description, and its expansion into finite sets of transforms.
//
// All transforms are obj_from_obj: a symmetry S maps the model onto itself, so a pose
// cam_from_obj is equivalent to cam_from_obj · S. Translations are in the model's unit (metres in
// symfm6d; BOP files give millimetres and are converted when read).
#pragma once

#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

#include <map>
#include <string>
#include <vector>

namespace symfm6d::geometry {

/// A continuous rotational symmetry about the line through `offset` along `axis`.
struct ContinuousSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   ///< Unit length.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< A point on the axis, object frame.
};

/// A discrete rotational symmetry of order n about a line: rotations by k·360°/n, k = 1..n−1.
struct RotationalSymmetry {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  int order = 2;  ///< n >= 2.
};

struct ObjectSymmetry {
  /// Discrete symmetries as transforms, identity excluded (BOP symmetries_discrete).
  std::vector<Rigid3d> discrete;
  /// Continuous symmetries (BOP symmetries_continuous).
  std::vector<ContinuousSymmetry> continuous;

  bool empty() const { return discrete.empty() && continuous.empty(); }
  /// Throws when an axis is zero or not finite, naming `what`.
  void Check(const std::string& what = "symmetry") const;

  /// Adds the n−1 non-identity rotations of a discrete rotational symmetry.
  void AddRotational(const RotationalSymmetry& rotational);
};

/// bop_toolkit's get_symmetry_transformations: the identity and the discrete transforms, each
/// composed with n = ceil(π / max_sym_disc_step) steps of every continuous symmetry
/// (continuous ∘ discrete). Count: (1 + |discrete|)·n with continuous symmetries, else
/// 1 + |discrete|. Identity first.
std::vector<Rigid3d> SymmetryTransformsBop(const ObjectSymmetry& symmetry,
                                           double max_sym_disc_step = 0.01);

/// The reference's symmetry hypotheses for the symmetry-aware loss: each continuous axis is
/// discretised into `continuous_steps` rotations (k·360°/steps), and all discrete and discretised
/// transforms are composed into their group (closure under composition, duplicates removed),
/// identity first. A single axis of order n yields n transforms; no symmetry yields {identity}.
std::vector<Rigid3d> SymmetryHypotheses(const ObjectSymmetry& symmetry, int continuous_steps = 16);

/// Reads the reference's symmetries.txt (CSV with header
/// obj, rot{1..3}_{x,y,z}, n_rot{1..3}, refl{1..3}_{x,y,z}, ctr_{x,y,z}; columns found by name;
/// NaN marks an unused axis; n_rot INF marks a continuous axis). Values in metres.
/// Reflections are ignored (the reference's YCB file has none). Returns object name → symmetry.
/// Throws with the file, line and column on a malformed file.
std::map<std::string, ObjectSymmetry> ReadReferenceSymmetries(const std::string& path);

/// Object id → record of a BOP models_info.json.
struct BopModelInfo {
  double diameter_mm = 0;
  Eigen::Vector3d min_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_mm = Eigen::Vector3d::Zero();
  ObjectSymmetry symmetry;  ///< Converted to metres.
};

/// Reads a BOP models_info.json (symmetries_discrete: 16 row-major numbers, mm;
/// symmetries_continuous: {axis, offset mm}). Throws naming the file and the object on bad input.
std::map<int, BopModelInfo> ReadBopModelsInfo(const std::string& path);
/// Parses the same from JSON text; `what` names the source in errors.
std::map<int, BopModelInfo> ParseBopModelsInfo(const std::string& json_text,
                                               const std::string& what);

}  // namespace symfm6d::geometry
