#include "symfm6d/geometry/symmetry.h"

#include "symfm6d/core/check.h"

#include <cmath>

namespace symfm6d::geometry {
namespace {

bool SameTransform(const Rigid3d& a, const Rigid3d& b) {
  return (a.rotation() - b.rotation()).cwiseAbs().maxCoeff() < 1e-6 &&
         (a.translation() - b.translation()).cwiseAbs().maxCoeff() < 1e-7;
}

constexpr size_t kMaxGroupSize = 4096;

}  // namespace

void ObjectSymmetry::Check(const std::string& what) const {
  for (size_t i = 0; i < continuous.size(); ++i) {
    SYMFM6D_CHECK(continuous[i].axis.allFinite() && continuous[i].axis.norm() > 1e-9, what,
                  ": continuous symmetry ", i, " has a zero or non-finite axis");
    SYMFM6D_CHECK_FINITE(continuous[i].offset, what, ": continuous symmetry ", i, " offset");
  }
  for (size_t i = 0; i < discrete.size(); ++i) {
    SYMFM6D_CHECK(IsRotationMatrix(discrete[i].rotation()), what, ": discrete symmetry ", i,
                  " is not a rotation");
    SYMFM6D_CHECK_FINITE(discrete[i].translation(), what, ": discrete symmetry ", i);
  }
}

void ObjectSymmetry::AddRotational(const RotationalSymmetry& rotational) {
  SYMFM6D_CHECK(rotational.order >= 2, "rotational symmetry order must be >= 2, got ",
                rotational.order);
  for (int k = 1; k < rotational.order; ++k) {
    discrete.push_back(
        Rigid3d::AxisAngle(rotational.axis, 2.0 * M_PI * k / rotational.order, rotational.offset));
  }
}

std::vector<Rigid3d> SymmetryTransformsBop(const ObjectSymmetry& symmetry,
                                           double max_sym_disc_step) {
  SYMFM6D_CHECK(max_sym_disc_step > 0 && max_sym_disc_step < 1,
                "max_sym_disc_step must be in (0, 1), got ", max_sym_disc_step);
  symmetry.Check();
  std::vector<Rigid3d> discrete = {Rigid3d()};
  discrete.insert(discrete.end(), symmetry.discrete.begin(), symmetry.discrete.end());
  std::vector<Rigid3d> continuous;
  const int steps = static_cast<int>(std::ceil(M_PI / max_sym_disc_step));
  for (const ContinuousSymmetry& c : symmetry.continuous) {
    for (int i = 0; i < steps; ++i) {
      continuous.push_back(Rigid3d::AxisAngle(c.axis, i * 2.0 * M_PI / steps, c.offset));
    }
  }
  if (continuous.empty()) return discrete;
  std::vector<Rigid3d> out;
  out.reserve(discrete.size() * continuous.size());
  for (const Rigid3d& d : discrete) {
    for (const Rigid3d& c : continuous) out.push_back(c * d);
  }
  return out;
}

std::vector<Rigid3d> SymmetryHypotheses(const ObjectSymmetry& symmetry, int continuous_steps) {
  SYMFM6D_CHECK(continuous_steps >= 1, "continuous_steps must be >= 1, got ", continuous_steps);
  symmetry.Check();
  std::vector<Rigid3d> generators = symmetry.discrete;
  for (const ContinuousSymmetry& c : symmetry.continuous) {
    if (continuous_steps > 1) {
      generators.push_back(Rigid3d::AxisAngle(c.axis, 2.0 * M_PI / continuous_steps, c.offset));
    }
  }
  // Closure under composition with the generators (breadth first), identity first.
  std::vector<Rigid3d> group = {Rigid3d()};
  for (size_t next = 0; next < group.size(); ++next) {
    for (const Rigid3d& g : generators) {
      const Rigid3d candidate = g * group[next];
      bool known = false;
      for (const Rigid3d& h : group) {
        if (SameTransform(h, candidate)) {
          known = true;
          break;
        }
      }
      if (known) continue;
      group.push_back(
          Rigid3d::Unchecked(ProjectToRotation(candidate.rotation()), candidate.translation()));
      SYMFM6D_CHECK(group.size() <= kMaxGroupSize,
                    "symmetry transforms do not form a finite group "
                    "(more than ",
                    kMaxGroupSize, " elements): check the axes and orders");
    }
  }
  return group;
}

}  // namespace symfm6d::geometry
