#include "symfm6d/mesh/symmetry_discovery.h"

#include "symfm6d/core/check.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/mesh/keypoints.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>

namespace symfm6d::mesh {
namespace {

using geometry::Rigid3d;

const std::vector<BuiltinObject>& Objects() {
  static const std::vector<BuiltinObject> objects = [] {
    BuiltinOptions options;
    options.texture_size = 256;
    std::vector<BuiltinObject> all = BuiltinObjects(options);
    for (BuiltinObject& extra : ExtraSymmetricObjects(options)) all.push_back(std::move(extra));
    return all;
  }();
  return objects;
}

const BuiltinObject& Object(int id) {
  for (const BuiltinObject& object : Objects()) {
    if (object.id == id) return object;
  }
  throw std::runtime_error("no object " + std::to_string(id));
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

// Distance from `point` to the line through `offset` along `axis`.
double LineDistance(const Eigen::Vector3d& point,
                    const Eigen::Vector3d& axis,
                    const Eigen::Vector3d& offset) {
  const Eigen::Vector3d d = point - offset;
  return (d - d.dot(axis.normalized()) * axis.normalized()).norm();
}

// Whether t is continuous ∘ discrete of `symmetry` within 1° and `tolerance` metres.
bool InGroup(const geometry::ObjectSymmetry& symmetry, const Rigid3d& t, double tolerance) {
  std::vector<Rigid3d> discrete = {Rigid3d()};
  discrete.insert(discrete.end(), symmetry.discrete.begin(), symmetry.discrete.end());
  for (const Rigid3d& d : discrete) {
    const Rigid3d rest = t * d.Inverse();
    if (geometry::RotationAngleDegrees(rest.rotation(), Eigen::Matrix3d::Identity()) < 1 &&
        rest.translation().norm() < tolerance) {
      return true;
    }
    for (const geometry::ContinuousSymmetry& c : symmetry.continuous) {
      const Eigen::AngleAxisd aa(rest.rotation());
      if (AngleDeg(aa.axis(), c.axis) < 1 && (rest * c.offset - c.offset).norm() < tolerance) {
        return true;
      }
    }
  }
  return false;
}

struct Known {
  int id;
  Eigen::Vector3d axis;
  int order;  // 0: continuous.
};

const Known kKnownAxes[] = {
    {13, Eigen::Vector3d::UnitZ(), 0}, {16, Eigen::Vector3d::UnitZ(), 4},
    {19, Eigen::Vector3d::UnitY(), 2}, {20, Eigen::Vector3d::UnitY(), 2},
    {21, Eigen::Vector3d::UnitY(), 4}, {22, Eigen::Vector3d::UnitZ(), 0},
    {24, Eigen::Vector3d::UnitZ(), 6},
};

TEST(SymmetryDiscovery, RefinementRecoversKnownAxesFromPerturbedPriors) {
  for (const Known& known : kKnownAxes) {
    const BuiltinObject& object = Object(known.id);
    SCOPED_TRACE(object.name);
    const SymmetryDiscovery discovery(object.mesh);
    // A prior 8° off the true axis and 3 % of the diameter off its line.
    const Eigen::Vector3d perpendicular = known.axis.unitOrthogonal();
    const Eigen::Vector3d prior =
        Eigen::AngleAxisd(8 * M_PI / 180, perpendicular.cross(known.axis).normalized()) *
        known.axis;
    const Eigen::Vector3d prior_offset = 0.03 * Diameter(object.mesh) * perpendicular;
    EXPECT_FALSE(discovery.Evaluate(prior, prior_offset, known.order).accepted);
    const AxisHypothesis h = discovery.Refine(prior, prior_offset, known.order);
    EXPECT_TRUE(h.accepted) << "error " << h.error << " m, spacing " << discovery.spacing()
                            << ", colour misses " << h.colour_miss;
    EXPECT_LT(AngleDeg(h.axis, known.axis), 1.0);
    EXPECT_LT(LineDistance(Eigen::Vector3d::Zero(), h.axis, h.offset), 0.002);
  }
}

TEST(SymmetryDiscovery, ClassifyAxisFindsTheOrderFromAPrior) {
  const BuiltinObject& clamp = Object(19);
  SymmetryDiscoveryOptions options;
  options.iterations = 40;
  const SymmetryDiscovery discovery(clamp.mesh, options);
  const Eigen::Vector3d prior =
      Eigen::AngleAxisd(5 * M_PI / 180, Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitY();
  const AxisHypothesis h = discovery.ClassifyAxis(prior, Eigen::Vector3d::Zero());
  EXPECT_TRUE(h.accepted);
  EXPECT_EQ(h.order, 2);
  EXPECT_LT(AngleDeg(h.axis, Eigen::Vector3d::UnitY()), 1.0);
  // The wood block's long axis, without refinement: order 4, not 8 or continuous.
  const SymmetryDiscovery block(Object(16).mesh);
  const AxisHypothesis z = block.ClassifyAxis(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(),
                                              /*refine=*/false);
  EXPECT_TRUE(z.accepted);
  EXPECT_EQ(z.order, 4);
}

// Discovery over every object, each its own ctest case: symmetry_all_objects_test.cc.

TEST(SymmetryDiscovery, MugHasNoGeometricSymmetryAndLabelsBreakCans) {
  SymmetryDiscoveryOptions geometry_only;
  geometry_only.use_texture = false;
  // The handle breaks the mug's axis even without looking at the texture.
  EXPECT_TRUE(DiscoverSymmetries(Object(14).mesh, geometry_only).empty());
  // A labelled can is geometrically a plain can: continuous axis and a flip...
  const geometry::ObjectSymmetry can = DiscoverSymmetries(Object(1).mesh, geometry_only);
  ASSERT_EQ(can.continuous.size(), 1u);
  EXPECT_LT(AngleDeg(can.continuous[0].axis, Eigen::Vector3d::UnitZ()), 1.0);
  EXPECT_EQ(can.discrete.size(), 1u);
  // ...and its label removes both (symmetry_all_objects_test.cc, obj01).
}

TEST(SymmetryDiscovery, DiscoveredSymmetriesGoIntoModelsInfo) {
  const BuiltinObject& brick = Object(21);
  const geometry::ObjectSymmetry found = DiscoverSymmetries(brick.mesh);
  std::map<int, geometry::BopModelInfo> models;
  models[21] = ComputeBopModelInfo(brick.mesh, found);
  const auto back = geometry::ParseBopModelsInfo(BopModelsInfoJson(models), "test");
  ASSERT_EQ(back.at(21).symmetry.discrete.size(), 7u);
  for (const Rigid3d& d : back.at(21).symmetry.discrete) {
    EXPECT_TRUE(InGroup(brick.symmetry, d, 0.002));
  }
}

TEST(SymmetryDiscovery, RejectsBadOptions) {
  SymmetryDiscoveryOptions options;
  options.max_order = 1;
  EXPECT_THROW(SymmetryDiscovery(Object(13).mesh, options), core::Error);
  const Mesh empty;
  EXPECT_THROW(SymmetryDiscovery discovery(empty), core::Error);
}

}  // namespace
}  // namespace symfm6d::mesh
