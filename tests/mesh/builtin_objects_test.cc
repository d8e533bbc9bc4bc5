#include "symfm6d/mesh/builtin_objects.h"

#include "symfm6d/core/check.h"
#include "symfm6d/eval/pose_error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace symfm6d::mesh {
namespace {

using geometry::Rigid3d;

const std::vector<BuiltinObject>& AllObjects() {
  static const std::vector<BuiltinObject> objects = [] {
    BuiltinOptions options;
    options.texture_size = 256;
    std::vector<BuiltinObject> all = BuiltinObjects(options);
    for (BuiltinObject& extra : ExtraSymmetricObjects(options)) all.push_back(std::move(extra));
    return all;
  }();
  return objects;
}

// How well an obj_from_obj transform maps an object onto itself: geometric ADD-S over dense
// surface samples, and the fraction of samples whose colour differs from the colour at the
// nearest sample to their image.
struct SelfMatch {
  double adds = 0;            // Metres.
  double spacing = 0;         // Mean nearest-neighbour distance of the samples (0.5·sqrt(A/n)).
  double colour_miss = 0;     // Fraction of colour queries off by more than 60 (BGR L2).
  bool vertices_map = false;  // Every vertex has a vertex within 1e-9 m at its image.
};

class ObjectProbe {
 public:
  explicit ObjectProbe(const BuiltinObject& object)
      : object_(object),
        samples_(SampleSurface(object.mesh, 12000, 11)),
        evaluator_(samples_.points) {
    spacing_ = 0.5 * std::sqrt(SurfaceArea(object.mesh) / samples_.points.cols());
    colours_.resize(3, samples_.points.cols());
    for (Eigen::Index i = 0; i < samples_.points.cols(); ++i) {
      colours_.col(i) = SampleTexture(object.mesh.texture, samples_.uvs(0, i), samples_.uvs(1, i));
    }
  }

  SelfMatch Match(const Rigid3d& symmetry) const {
    SelfMatch out;
    out.spacing = spacing_;
    out.adds = evaluator_.AddS(symmetry, Rigid3d());
    const int queries = 300;
    int misses = 0;
    for (int q = 0; q < queries; ++q) {
      const int i = q * 39;
      const Eigen::Vector3d image = symmetry * Eigen::Vector3d(samples_.points.col(i));
      // The best colour match among the samples within 2.5 spacings of the image (or the
      // nearest sample): a sample beside a colour edge may have its nearest neighbour across it.
      const Eigen::RowVectorXd d2 = (samples_.points.colwise() - image).colwise().squaredNorm();
      Eigen::Index j = 0;
      const double nearest = d2.minCoeff(&j);
      double best = (colours_.col(i) - colours_.col(j)).norm();
      const double radius2 = std::max(nearest, std::pow(2.5 * spacing_, 2));
      for (Eigen::Index k = 0; k < d2.size(); ++k) {
        if (d2(k) <= radius2) best = std::min(best, (colours_.col(i) - colours_.col(k)).norm());
      }
      misses += best > 60;
    }
    out.colour_miss = static_cast<double>(misses) / queries;
    const Eigen::Matrix3Xd& v = object_.mesh.vertices;
    out.vertices_map = true;
    for (Eigen::Index i = 0; i < v.cols() && out.vertices_map; ++i) {
      const Eigen::Vector3d image = symmetry * Eigen::Vector3d(v.col(i));
      out.vertices_map = (v.colwise() - image).colwise().squaredNorm().minCoeff() < 1e-18;
    }
    return out;
  }

 private:
  const BuiltinObject& object_;
  SurfaceSamples samples_;
  eval::AddSEvaluator evaluator_;
  Eigen::Matrix3Xd colours_;
  double spacing_ = 0;
};

bool IsSymmetry(const SelfMatch& m) { return m.adds < 3 * m.spacing && m.colour_miss < 0.05; }

// True when `t` is in the declared group: t · d⁻¹ is a rotation about a continuous axis (or the
// identity) for the identity or some discrete d.
bool InGroup(const geometry::ObjectSymmetry& symmetry, const Rigid3d& t) {
  std::vector<Rigid3d> discrete = {Rigid3d()};
  discrete.insert(discrete.end(), symmetry.discrete.begin(), symmetry.discrete.end());
  for (const Rigid3d& d : discrete) {
    const Rigid3d rest = t * d.Inverse();
    if (geometry::RotationAngleDegrees(rest.rotation(), Eigen::Matrix3d::Identity()) < 1e-6 &&
        rest.translation().norm() < 1e-9) {
      return true;
    }
    for (const geometry::ContinuousSymmetry& c : symmetry.continuous) {
      const Eigen::AngleAxisd aa(rest.rotation());
      const bool parallel = std::abs(std::abs(aa.axis().dot(c.axis.normalized())) - 1) < 1e-9;
      const bool through = (rest * c.offset - c.offset).norm() < 1e-9;
      if (parallel && through) return true;
    }
  }
  return false;
}

std::vector<Rigid3d> Probes() {
  std::vector<Rigid3d> probes;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double angle : {M_PI / 2, M_PI}) {
      probes.push_back(Rigid3d::AxisAngle(Eigen::Vector3d::Unit(axis), angle));
    }
  }
  return probes;
}

TEST(BuiltinObjects, TwentyOneYcbObjectsWithYcbsSymmetricSet) {
  BuiltinOptions options;
  options.texture_size = 256;
  const std::vector<BuiltinObject> objects = BuiltinObjects(options);
  ASSERT_EQ(objects.size(), 21u);
  std::vector<int> symmetric;
  for (size_t i = 0; i < objects.size(); ++i) {
    EXPECT_EQ(objects[i].id, static_cast<int>(i) + 1);
    if (!objects[i].symmetry.empty()) symmetric.push_back(objects[i].id);
  }
  EXPECT_EQ(symmetric, eval::YcbSymmetricClassIds());
  EXPECT_EQ(objects[0].name, "002_master_chef_can");
  EXPECT_EQ(objects[12].name, "024_bowl");
  EXPECT_EQ(objects[20].name, "061_foam_brick");
  EXPECT_EQ(BuiltinObjectById(13, options).name, "024_bowl");
  EXPECT_THROW(BuiltinObjectById(99, options), core::Error);
}

TEST(BuiltinObjects, ValidTexturedBboxCentredMeshesOfYcbSize) {
  for (const BuiltinObject& object : AllObjects()) {
    SCOPED_TRACE(object.name);
    EXPECT_NO_THROW(object.mesh.Check(object.name));
    EXPECT_TRUE(object.mesh.has_texture());
    EXPECT_TRUE(object.mesh.has_normals());
    EXPECT_LT(ComputeBoundingBox(object.mesh).centre().norm(), 1e-12);
    EXPECT_NO_THROW(object.symmetry.Check(object.name));
    if (object.ycb_diameter_mm > 0) {
      EXPECT_NEAR(1000 * Diameter(object.mesh), object.ycb_diameter_mm,
                  0.015 * object.ycb_diameter_mm);
    }
  }
}

TEST(BuiltinObjects, FacesPointOutwards) {
  // For a closed surface, the flux of the position through the outward faces is 3·volume > 0.
  for (const BuiltinObject& object : AllObjects()) {
    const Mesh& m = object.mesh;
    double volume6 = 0;
    for (int f = 0; f < m.num_faces(); ++f) {
      volume6 += m.vertices.col(m.faces(0, f))
                     .dot(m.vertices.col(m.faces(1, f)).cross(m.vertices.col(m.faces(2, f))));
    }
    EXPECT_GT(volume6, 0) << object.name;
  }
}

TEST(BuiltinObjects, DeclaredSymmetriesMapTheObjectOntoItself) {
  for (const BuiltinObject& object : AllObjects()) {
    if (object.symmetry.empty()) continue;
    SCOPED_TRACE(object.name);
    const ObjectProbe probe(object);
    for (const Rigid3d& s : object.symmetry.discrete) {
      const SelfMatch m = probe.Match(s);
      EXPECT_TRUE(IsSymmetry(m)) << "ADD-S " << m.adds << " m (spacing " << m.spacing
                                 << "), colour misses " << m.colour_miss;
      EXPECT_TRUE(m.vertices_map);
    }
    for (const geometry::ContinuousSymmetry& c : object.symmetry.continuous) {
      for (const double angle : {0.3, 1.0, 2.5, 4.0}) {
        const SelfMatch m = probe.Match(Rigid3d::AxisAngle(c.axis, angle, c.offset));
        EXPECT_TRUE(IsSymmetry(m)) << "angle " << angle << ": ADD-S " << m.adds << " m (spacing "
                                   << m.spacing << "), colour misses " << m.colour_miss;
      }
    }
  }
}

TEST(BuiltinObjects, RotationsOutsideTheGroupAreNotSymmetries) {
  for (const BuiltinObject& object : AllObjects()) {
    SCOPED_TRACE(object.name);
    const ObjectProbe probe(object);
    const bool discrete_only = object.symmetry.continuous.empty();
    double largest_90_adds = 0;
    for (const Rigid3d& t : Probes()) {
      const SelfMatch m = probe.Match(t);
      if (geometry::RotationAngleDegrees(t.rotation(), Eigen::Matrix3d::Identity()) < 91) {
        largest_90_adds = std::max(largest_90_adds, m.adds);
      }
      if (InGroup(object.symmetry, t)) {
        EXPECT_TRUE(IsSymmetry(m)) << "a group element fails: ADD-S " << m.adds;
        continue;
      }
      const bool broken = m.adds > 6 * m.spacing || m.colour_miss > 0.1 ||
                          (discrete_only && !object.symmetry.empty() && !m.vertices_map);
      EXPECT_TRUE(broken) << "rotation " << Eigen::AngleAxisd(t.rotation()).angle() << " about "
                          << Eigen::AngleAxisd(t.rotation()).axis().transpose()
                          << " looks like a symmetry: ADD-S " << m.adds << " m (spacing "
                          << m.spacing << "), colour misses " << m.colour_miss;
    }
    if (object.symmetry.empty()) {
      // ADD-S of some 90° rotation is clearly > 0 (for labelled cans only about a non-axis).
      EXPECT_GT(largest_90_adds, 6 * probe.Match(Rigid3d()).spacing);
    }
  }
}

}  // namespace
}  // namespace symfm6d::mesh
