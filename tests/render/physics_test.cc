#include "symfm6d/render/physics.h"

#include "symfm6d/core/check.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/render/generator.h"
#include "symfm6d/render/scene.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/render/render_test_util.h"
#include "tests/testing/error_matchers.h"

namespace symfm6d::render {
namespace {

using testing_util::MakeBox;

using testing::ErrorMessage;

// Boxes and cans, convex (so that MeasureContacts' hulls are their true shapes).
std::vector<CatalogueObject> MakeConvexCatalogue() {
  std::vector<CatalogueObject> catalogue;
  const double sizes[4][3] = {
      {0.06, 0.06, 0.12}, {0.16, 0.06, 0.21}, {0.09, 0.04, 0.18}, {0.10, 0.05, 0.05}};
  for (int k = 0; k < 4; ++k) {
    catalogue.push_back(MakeCatalogueObject(k + 1, "box" + std::to_string(k),
                                            MakeBox(sizes[k][0], sizes[k][1], sizes[k][2]), {}));
  }
  for (int id : {4, 6, 22}) {  // Tomato soup can, tuna can, plain can.
    mesh::BuiltinObject object = mesh::BuiltinObjectById(id);
    catalogue.push_back(MakeCatalogueObject(10 + id, object.name, object.mesh, {}));
  }
  return catalogue;
}

// MakeConvexCatalogue(), built once.
const std::vector<CatalogueObject>& ConvexCatalogue() {
  static const std::vector<CatalogueObject> catalogue = MakeConvexCatalogue();
  return catalogue;
}

TEST(CollisionShapes, PrimitivesHullsAndCompounds) {
  const CollisionShape box = MakeCollisionShape(MakeBox(0.1, 0.2, 0.3));
  EXPECT_EQ(box.kind, CollisionShape::Kind::kBox);
  EXPECT_TRUE(box.box.half_extents.isApprox(Eigen::Vector3d(0.05, 0.1, 0.15), 1e-12));
  EXPECT_NEAR(box.volume, 0.006, 1e-12);

  const mesh::Mesh can = mesh::BuiltinObjectById(22).mesh;  // plain_can: a plain cylinder.
  const CollisionShape cylinder = MakeCollisionShape(can);
  ASSERT_EQ(cylinder.kind, CollisionShape::Kind::kCylinder);
  const Eigen::Vector3d extent =
      can.vertices.rowwise().maxCoeff() - can.vertices.rowwise().minCoeff();
  EXPECT_NEAR(cylinder.box.half_extents.x(), extent.x() / 2, 1e-6);
  EXPECT_NEAR(cylinder.box.half_extents.z(), extent.z() / 2, 1e-6);

  // A bottle: a simplified convex hull of a few dozen of its own vertices.
  const mesh::Mesh bottle = mesh::BuiltinObjectById(5).mesh;
  const CollisionShape hull = MakeCollisionShape(bottle);
  ASSERT_EQ(hull.kind, CollisionShape::Kind::kHull);
  EXPECT_GE(hull.hull_points.cols(), 12);
  EXPECT_LE(hull.hull_points.cols(), 64);
  for (int k = 0; k < hull.hull_points.cols(); ++k) {
    const double nearest =
        (bottle.vertices.colwise() - hull.hull_points.col(k)).colwise().norm().minCoeff();
    EXPECT_LT(nearest, 1e-6);
  }

  // The bowl is concave: a shell of boxes inside its bounding box, none of them inside its hollow
  // (every box centre close to the surface).
  const mesh::Mesh bowl = mesh::BuiltinObjectById(13).mesh;
  const CollisionShape shell = MakeCollisionShape(bowl);
  ASSERT_EQ(shell.kind, CollisionShape::Kind::kCompound);
  EXPECT_GE(shell.boxes.size(), 10u);
  const Eigen::Vector3d lo = bowl.vertices.rowwise().minCoeff(),
                        hi = bowl.vertices.rowwise().maxCoeff();
  for (const CollisionBox& b : shell.boxes) {
    EXPECT_TRUE(((b.centre - b.half_extents).array() >= lo.array() - 0.0031).all());
    EXPECT_TRUE(((b.centre + b.half_extents).array() <= hi.array() + 0.0031).all());
  }
  // The centre of the bowl's opening, halfway up, is free.
  const Eigen::Vector3d inside(0, 0, 0.5 * (lo.z() + hi.z()) + 0.01);
  for (const CollisionBox& b : shell.boxes) {
    EXPECT_FALSE(((inside - b.centre).cwiseAbs().array() <= b.half_extents.array()).all());
  }
}

TEST(PhysicsPlacement, ObjectsComeToRestOnTheTableOrOnEachOther) {
  const std::vector<CatalogueObject>& catalogue = ConvexCatalogue();
  PlacementOptions options;
  options.method = PlacementMethod::kPhysics;
  options.objects_min = 8;
  options.objects_max = 10;
  options.distinct = false;
  options.area_x = 0.35;  // Crowded: stacking and leaning.
  options.area_y = 0.35;
  const TableOptions table;
  int stacked = 0;
  for (uint64_t seed : {1u, 2u}) {
    const std::vector<PlacedObject> placed = PlaceObjects(catalogue, options, table, seed);
    ASSERT_GE(placed.size(), 8u);
    ASSERT_LE(placed.size(), 10u);
    std::vector<const Eigen::Matrix3Xd*> vertices;
    std::vector<geometry::Rigid3d> poses;
    for (const PlacedObject& object : placed) {
      EXPECT_EQ(object.obj_id, catalogue[object.catalogue_index].obj_id);
      EXPECT_TRUE(geometry::IsRotationMatrix(object.world_from_obj.rotation(), 1e-9));
      vertices.push_back(&catalogue[object.catalogue_index].mesh.vertices);
      poses.push_back(object.world_from_obj);
      EXPECT_LT(std::abs(object.world_from_obj.translation().x()), table.size_x / 2);
      EXPECT_LT(std::abs(object.world_from_obj.translation().y()), table.size_y / 2);
    }
    const ContactReport report = MeasureContacts(vertices, poses);
    // Penetration (into the table or between objects) stays within the hull simplification and
    // Bullet's margins.
    EXPECT_LT(report.max_penetration, 0.004) << "seed " << seed;
    constexpr double kTouch = 0.004;
    for (size_t k = 0; k < placed.size(); ++k) {
      const bool on_table = std::abs(report.lowest_z[k]) < kTouch;
      const bool on_other = report.nearest_distance[k] < kTouch;
      EXPECT_TRUE(on_table || on_other)
          << "seed " << seed << " object " << k << " floats: lowest z " << report.lowest_z[k]
          << ", nearest object " << report.nearest_distance[k];
      if (!on_table) ++stacked;
    }
  }
  EXPECT_GE(stacked, 1) << "no object rests on another: no clutter";
}

TEST(PhysicsPlacement, DeterministicForASeed) {
  const std::vector<CatalogueObject>& catalogue = ConvexCatalogue();
  PlacementOptions options;
  options.objects_min = 6;
  options.objects_max = 8;
  const std::vector<PlacedObject> a = PlaceObjects(catalogue, options, TableOptions(), 5);
  const std::vector<PlacedObject> b = PlaceObjects(catalogue, options, TableOptions(), 5);
  const std::vector<PlacedObject> c = PlaceObjects(catalogue, options, TableOptions(), 6);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].obj_id, b[i].obj_id);
    EXPECT_EQ(a[i].world_from_obj.ToMatrix4(), b[i].world_from_obj.ToMatrix4());  // Bit-identical.
  }
  EXPECT_NE(a[0].world_from_obj.ToMatrix4(), c[0].world_from_obj.ToMatrix4());
}

TEST(PhysicsPlacement, ObjectsThatFallOffAreDroppedAndAttemptsRetried) {
  const std::vector<CatalogueObject>& catalogue = ConvexCatalogue();
  // A small table, the walls at its edges: after the walls go, some objects fall off.
  TableOptions table;
  table.size_x = table.size_y = 0.3;
  PlacementOptions options;
  options.objects_min = 4;
  options.objects_max = 6;
  options.area_x = options.area_y = 0.3;
  options.distinct = false;
  // A seed whose first attempt loses too many objects, so that the retry path runs.
  options.scene_attempts = 1;
  int seed = -1;
  for (int s = 0; s < 30 && seed < 0; ++s) {
    if (!ErrorMessage([&] { PlaceObjects(catalogue, options, table, s); }).empty()) seed = s;
  }
  ASSERT_GE(seed, 0) << "no first attempt lost objects";
  options.scene_attempts = 8;
  const std::vector<PlacedObject> placed = PlaceObjects(catalogue, options, table, seed);
  EXPECT_GE(placed.size(), 4u);
  for (const PlacedObject& object : placed) {
    const Eigen::Vector3d t = object.world_from_obj.translation();
    EXPECT_GT(t.z(), 0);
    EXPECT_LT(std::abs(t.x()), table.size_x / 2);
    EXPECT_LT(std::abs(t.y()), table.size_y / 2);
  }

  // A table too small to keep objects_min objects: a clear error naming the keys.
  table.size_x = table.size_y = 0.12;
  options.area_x = options.area_y = 0.12;
  options.objects_min = 6;
  options.scene_attempts = 2;
  const std::string message = ErrorMessage([&] { PlaceObjects(catalogue, options, table, 0); });
  EXPECT_NE(message.find("placement.objects_min"), std::string::npos) << message;
  EXPECT_NE(message.find("table.size_x"), std::string::npos) << message;
  EXPECT_NE(message.find("placement.scene_attempts = 2"), std::string::npos) << message;
}

TEST(PhysicsPlacement, ASceneThatDoesNotComeToRestFails) {
  const std::vector<CatalogueObject>& catalogue = ConvexCatalogue();
  PlacementOptions options;
  options.objects_min = options.objects_max = 6;
  options.scene_attempts = 2;
  options.physics.walls_s = 0.01;     // Still falling when the walls go ...
  options.physics.release_s = 0.301;  // ... and when the time is up.
  const std::string message =
      ErrorMessage([&] { PlaceObjects(catalogue, options, TableOptions(), 0); });
  EXPECT_NE(message.find("did not come to rest"), std::string::npos) << message;
  EXPECT_NE(message.find("placement.physics.release_s"), std::string::npos) << message;
}

TEST(PhysicsPlacement, ConfigKeys) {
  SceneOptions options;
  EXPECT_EQ(options.placement.method, PlacementMethod::kPhysics);
  ParseSceneConfig("placement: {method: simple, physics: {rate_hz: 120, walls_s: 0.5}}", "inline",
                   options);
  EXPECT_EQ(options.placement.method, PlacementMethod::kSimple);
  EXPECT_DOUBLE_EQ(options.placement.physics.rate_hz, 120);
  EXPECT_DOUBLE_EQ(options.placement.physics.walls_s, 0.5);
  auto error = [](const std::string& yaml) {
    SceneOptions o;
    return ErrorMessage([&] { ParseSceneConfig(yaml, "test.yaml", o); });
  };
  EXPECT_NE(error("placement: {method: magic}").find("placement.method"), std::string::npos);
  EXPECT_NE(error("placement: {physics: {rte_hz: 240}}").find("placement.physics.rte_hz"),
            std::string::npos);
  EXPECT_NE(error("placement: {physics: {rate_hz: 5}}").find("rate_hz"), std::string::npos);
  EXPECT_NE(error("light: {shadow_map_size: 3}").find("shadow_map_size"), std::string::npos);
}

}  // namespace
}  // namespace symfm6d::render
