// Symmetry discovery over every object, one ctest case each (they run in parallel): the 21
// built-in YCB-Video-like objects and the 3 extras, with the options the apps use
// (symfm6d_objects prepare --discover-symmetries: SymmetryDiscovery::Discover from its candidate
// axes, default options), must recover every declared axis within 1° and 2 mm, with its kind and
// order, and nothing else; the scanned meshes (scripts/fetch_scans.sh) must show no symmetry even
// on geometry alone. Each case prints one "discovery:" line with its axis errors.
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/mesh/mesh_io.h"
#include "symfm6d/mesh/scanned_objects.h"
#include "symfm6d/mesh/symmetry_discovery.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "tests/mesh/scans.h"

namespace symfm6d::mesh {
namespace {

using Eigen::Vector3d;
using geometry::Rigid3d;

constexpr double kMaxAngleDeg = 1.0;     // Every declared axis within this...
constexpr double kMaxLineDistM = 0.002;  // ...and its line within this of the declared one.

double AngleDeg(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

double LineDistance(const Vector3d& point, const Vector3d& axis, const Vector3d& offset) {
  const Vector3d d = point - offset;
  const Vector3d a = axis.normalized();
  return (d - d.dot(a) * a).norm();
}

// The rotation axis of a discrete symmetry, a point on it, and its angle in degrees.
struct RotationAxis {
  Vector3d axis;
  Vector3d offset;
  double angle_deg;
};

RotationAxis AxisOf(const Rigid3d& t) {
  const Eigen::AngleAxisd aa(t.rotation());
  // The points c on the axis are fixed: R c + t = c, so (I − R) c = t; the minimum-norm one.
  const Eigen::Matrix3d a = Eigen::Matrix3d::Identity() - t.rotation();
  const Vector3d c =
      a.jacobiSvd(Eigen::ComputeFullU | Eigen::ComputeFullV).solve(t.translation()).eval();
  return {aa.axis(), c, aa.angle() * 180 / M_PI};
}

// Whether t is continuous ∘ discrete of `symmetry` within kMaxAngleDeg and `tolerance` metres.
bool InGroup(const geometry::ObjectSymmetry& symmetry, const Rigid3d& t, double tolerance) {
  std::vector<Rigid3d> discrete = {Rigid3d()};
  discrete.insert(discrete.end(), symmetry.discrete.begin(), symmetry.discrete.end());
  for (const Rigid3d& d : discrete) {
    const Rigid3d rest = t * d.Inverse();
    if (geometry::RotationAngleDegrees(rest.rotation(), Eigen::Matrix3d::Identity()) <
            kMaxAngleDeg &&
        rest.translation().norm() < tolerance) {
      return true;
    }
    for (const geometry::ContinuousSymmetry& c : symmetry.continuous) {
      const Eigen::AngleAxisd aa(rest.rotation());
      if (AngleDeg(aa.axis(), c.axis) < kMaxAngleDeg &&
          (rest * c.offset - c.offset).norm() < tolerance) {
        return true;
      }
    }
  }
  return false;
}

std::string Describe(const geometry::ObjectSymmetry& s) {
  std::string text = std::to_string(s.continuous.size()) + " continuous, " +
                     std::to_string(s.discrete.size()) + " discrete";
  for (const auto& c : s.continuous) {
    text += "; continuous axis (" + std::to_string(c.axis.x()) + ", " + std::to_string(c.axis.y()) +
            ", " + std::to_string(c.axis.z()) + ")";
  }
  for (const Rigid3d& d : s.discrete) {
    const RotationAxis r = AxisOf(d);
    text += "; " + std::to_string(r.angle_deg) + " deg about (" + std::to_string(r.axis.x()) +
            ", " + std::to_string(r.axis.y()) + ", " + std::to_string(r.axis.z()) + ")";
  }
  return text;
}

// Checks `found` against the declared `truth`; returns the largest axis error in degrees (over
// the continuous axes and every discrete rotation) and appends per-axis notes to `notes`.
double CheckAgainstTruth(const geometry::ObjectSymmetry& truth,
                         const geometry::ObjectSymmetry& found,
                         std::string* notes) {
  double worst = 0;
  // Continuous axes: same count; each declared one matched within 1° and 2 mm.
  EXPECT_EQ(found.continuous.size(), truth.continuous.size()) << Describe(found);
  for (const geometry::ContinuousSymmetry& t : truth.continuous) {
    double best = 180;
    const geometry::ContinuousSymmetry* match = nullptr;
    for (const geometry::ContinuousSymmetry& f : found.continuous) {
      if (AngleDeg(f.axis, t.axis) < best) best = AngleDeg(f.axis, t.axis), match = &f;
    }
    EXPECT_LT(best, kMaxAngleDeg) << "continuous axis not recovered: " << Describe(found);
    if (match != nullptr) {
      EXPECT_LT(LineDistance(t.offset, match->axis, match->offset), kMaxLineDistM);
    }
    worst = std::max(worst, best);
    *notes += " continuous " + std::to_string(best) + " deg;";
  }
  EXPECT_EQ(found.discrete.size(), truth.discrete.size()) << Describe(found);
  if (truth.continuous.empty()) {
    // Discrete only: each declared axis of order n must have exactly its n − 1 rotations among the
    // found ones (same axis within 5° so that an inexact one is counted, then checked to 1°), so
    // every axis is recovered with its order and there is no other.
    std::vector<bool> declared_done(truth.discrete.size(), false);
    size_t matched = 0;
    for (size_t i = 0; i < truth.discrete.size(); ++i) {
      if (declared_done[i]) continue;
      const RotationAxis axis = AxisOf(truth.discrete[i]);
      int order = 1;
      for (size_t j = i; j < truth.discrete.size(); ++j) {
        if (AngleDeg(AxisOf(truth.discrete[j]).axis, axis.axis) < 5) {
          declared_done[j] = true;
          ++order;
        }
      }
      int found_order = 1;
      double axis_error = 0;
      for (const Rigid3d& f : found.discrete) {
        const RotationAxis r = AxisOf(f);
        if (AngleDeg(r.axis, axis.axis) < 5) {
          ++found_order;
          axis_error = std::max(axis_error, AngleDeg(r.axis, axis.axis));
          EXPECT_LT(LineDistance(axis.offset, r.axis, r.offset), kMaxLineDistM);
        }
      }
      matched += found_order - 1;
      EXPECT_EQ(found_order, order)
          << "axis (" << axis.axis.transpose() << "): " << Describe(found);
      EXPECT_LT(axis_error, kMaxAngleDeg) << "axis (" << axis.axis.transpose() << ")";
      worst = std::max(worst, axis_error);
      *notes += " " + std::to_string(order) + "-fold " + std::to_string(axis_error) + " deg;";
    }
    EXPECT_EQ(matched, found.discrete.size())
        << "rotations about undeclared axes: " << Describe(found);
  } else {
    // With a continuous axis, a 2-fold flip's axis is any perpendicular one: check the flips are
    // perpendicular to the axis (error: their tilt) and rotate by 180°.
    for (const Rigid3d& f : found.discrete) {
      const RotationAxis r = AxisOf(f);
      const double tilt = 90 - AngleDeg(r.axis, truth.continuous[0].axis);
      EXPECT_LT(tilt, kMaxAngleDeg);
      EXPECT_NEAR(r.angle_deg, 180, kMaxAngleDeg);
      worst = std::max(worst, tilt);
      *notes += " flip " + std::to_string(tilt) + " deg;";
    }
  }
  // And both ways as groups: every declared transform is found and every found one is declared.
  for (const Rigid3d& t : truth.discrete) {
    EXPECT_TRUE(InGroup(found, t, kMaxLineDistM)) << Describe(found);
  }
  for (const Rigid3d& f : found.discrete) {
    EXPECT_TRUE(InGroup(truth, f, kMaxLineDistM)) << Describe(found);
  }
  return worst;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

class BuiltinSymmetry : public ::testing::TestWithParam<int> {};

TEST_P(BuiltinSymmetry, DiscoversExactlyTheDeclaredSymmetries) {
  const BuiltinObject object = BuiltinObjectById(GetParam());
  SCOPED_TRACE(object.name);
  const auto start = std::chrono::steady_clock::now();
  const geometry::ObjectSymmetry found = DiscoverSymmetries(object.mesh);
  const double seconds = Seconds(start);
  std::string notes;
  double worst = 0;
  if (object.symmetry.empty()) {
    EXPECT_TRUE(found.empty()) << Describe(found);
    notes = " none found;";
  } else {
    worst = CheckAgainstTruth(object.symmetry, found, &notes);
  }
  std::printf("discovery: %s | declared %s | worst axis error %.3f deg |%s %.2f s\n",
              object.name.c_str(), Describe(object.symmetry).c_str(), worst, notes.c_str(),
              seconds);
}

// 1..21: the YCB-Video-like set; 22..24: the extras.
INSTANTIATE_TEST_SUITE_P(AllObjects,
                         BuiltinSymmetry,
                         ::testing::Range(1, 25),
                         [](const ::testing::TestParamInfo<int>& info) {
                           char name[16];
                           std::snprintf(name, sizeof(name), "obj%02d", info.param);
                           return std::string(name);
                         });

class ScanSymmetry : public ::testing::TestWithParam<std::string> {};

TEST_P(ScanSymmetry, FindsNoSymmetryOnGeometryAlone) {
  const std::string file = GetParam();
  const std::string missing = testing::MissingScan(file);
  ASSERT_TRUE(missing.empty()) << missing;
  const std::string stem = std::filesystem::path(file).stem().string();
  // As symfm6d_objects prepare --size-cm 12 and the generator's catalogue prepare it.
  const Mesh mesh = PrepareScan(ReadMesh(testing::ScansDir() + "/" + file), stem);
  // Geometry only: the random texture would break any symmetry by itself, so this is the
  // stronger check (a textured hypothesis is accepted only when it is accepted geometrically).
  SymmetryDiscoveryOptions options;
  options.use_texture = false;
  const auto start = std::chrono::steady_clock::now();
  const SymmetryDiscovery discovery(mesh, options);
  const geometry::ObjectSymmetry found = discovery.Discover();
  const double seconds = Seconds(start);
  EXPECT_TRUE(found.empty()) << stem << ": " << Describe(found);
  std::printf("discovery: %s (%d faces) | declared none | found %s | %.2f s\n", stem.c_str(),
              mesh.num_faces(), Describe(found).c_str(), seconds);
}

INSTANTIATE_TEST_SUITE_P(Scans,
                         ScanSymmetry,
                         ::testing::ValuesIn(testing::ScanFiles()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return std::filesystem::path(info.param).stem().string();
                         });

}  // namespace
}  // namespace symfm6d::mesh
