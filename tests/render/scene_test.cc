#include "symfm6d/render/scene.h"

#include "symfm6d/core/check.h"
#include "symfm6d/mesh/mesh_io.h"
#include "symfm6d/render/rig.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "tests/render/render_test_util.h"
#include "tests/testing/error_matchers.h"

namespace symfm6d::render {
namespace {

using testing_util::MakeBox;

std::vector<CatalogueObject> BoxCatalogue() {
  std::vector<CatalogueObject> catalogue;
  const double sizes[6][3] = {{0.06, 0.06, 0.12}, {0.16, 0.06, 0.21}, {0.09, 0.04, 0.18},
                              {0.07, 0.07, 0.10}, {0.10, 0.05, 0.05}, {0.05, 0.05, 0.05}};
  for (int k = 0; k < 6; ++k) {
    catalogue.push_back(MakeCatalogueObject(k + 1, "box" + std::to_string(k),
                                            MakeBox(sizes[k][0], sizes[k][1], sizes[k][2]), {}));
  }
  return catalogue;
}

using testing::ErrorMessage;

TEST(RestPoses, SixFacesUprightFirst) {
  const std::vector<RestPose> poses = ComputeRestPoses(MakeBox(0.1, 0.2, 0.3));
  ASSERT_EQ(poses.size(), 6u);
  EXPECT_TRUE(poses[0].rotation.isIdentity(1e-12));
  EXPECT_NEAR(poses[0].height, 0.3, 1e-12);
  EXPECT_NEAR(poses[0].min_z, -0.15, 1e-12);
  EXPECT_NEAR(poses[2].height, 0.1, 1e-12);  // Lying on its −x face.
  for (const RestPose& pose : poses) {
    EXPECT_TRUE(geometry::IsRotationMatrix(pose.rotation));
    const Eigen::Vector2d size = pose.footprint_max - pose.footprint_min;
    EXPECT_NEAR(size.x() * size.y() * pose.height, 0.1 * 0.2 * 0.3, 1e-12);
  }
}

TEST(Footprints, SeparatingAxisOverlap) {
  Footprint a{{0, 0}, {0.1, 0.05}, 0.0};
  Footprint b{{0.25, 0}, {0.1, 0.05}, 0.0};
  EXPECT_FALSE(FootprintsOverlap(a, b));
  b.centre.x() = 0.19;
  EXPECT_TRUE(FootprintsOverlap(a, b));
  // Rotated by 90°, b's long axis is along y: the x gap reopens.
  b.yaw = M_PI / 2;
  b.centre.x() = 0.16;
  EXPECT_FALSE(FootprintsOverlap(a, b));
  b.centre.x() = 0.14;
  EXPECT_TRUE(FootprintsOverlap(a, b));
}

TEST(Placement, ObjectsRestOnTheTableWithoutOverlap) {
  const std::vector<CatalogueObject> catalogue = BoxCatalogue();
  PlacementOptions options;
  options.method = PlacementMethod::kSimple;
  options.objects_min = 8;
  options.objects_max = 12;
  options.area_x = 0.7;
  options.area_y = 0.7;
  const TableOptions table;
  for (uint64_t seed : {1u, 2u, 3u}) {
    const std::vector<PlacedObject> placed = PlaceObjects(catalogue, options, table, seed);
    ASSERT_GE(placed.size(), 8u);
    ASSERT_LE(placed.size(), 12u);
    for (size_t i = 0; i < placed.size(); ++i) {
      const CatalogueObject& object = catalogue[placed[i].catalogue_index];
      EXPECT_EQ(object.obj_id, placed[i].obj_id);
      const Eigen::Matrix3Xd world = placed[i].world_from_obj * object.mesh.vertices;
      EXPECT_NEAR(world.row(2).minCoeff(), 0.0, 1e-9);  // Resting on z = 0.
      EXPECT_LE(world.row(0).cwiseAbs().maxCoeff(), options.area_x / 2 + 1e-9);
      EXPECT_LE(world.row(1).cwiseAbs().maxCoeff(), options.area_y / 2 + 1e-9);
      // The footprint is the xy extent of the vertices.
      const Footprint& f = placed[i].footprint;
      const Eigen::Matrix2d yaw = Eigen::Rotation2Dd(f.yaw).toRotationMatrix();
      const Eigen::Matrix2Xd local = yaw.transpose() * (world.topRows<2>().colwise() - f.centre);
      EXPECT_NEAR(local.row(0).cwiseAbs().maxCoeff(), f.half_size.x(), 1e-9);
      EXPECT_NEAR(local.row(1).cwiseAbs().maxCoeff(), f.half_size.y(), 1e-9);
      for (size_t j = 0; j < i; ++j) {
        EXPECT_FALSE(FootprintsOverlap(placed[i].footprint, placed[j].footprint)) << i << " " << j;
      }
    }
  }
}

TEST(Placement, DeterministicForASeed) {
  const std::vector<CatalogueObject> catalogue = BoxCatalogue();
  PlacementOptions options;
  options.method = PlacementMethod::kSimple;
  const std::vector<PlacedObject> a = PlaceObjects(catalogue, options, TableOptions(), 42);
  const std::vector<PlacedObject> b = PlaceObjects(catalogue, options, TableOptions(), 42);
  const std::vector<PlacedObject> c = PlaceObjects(catalogue, options, TableOptions(), 43);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].obj_id, b[i].obj_id);
    EXPECT_EQ(a[i].world_from_obj.ToMatrix4(), b[i].world_from_obj.ToMatrix4());
  }
  EXPECT_NE(a[0].world_from_obj.ToMatrix4(), c[0].world_from_obj.ToMatrix4());
}

TEST(Placement, ImpossibleConfigurationNamesTheKey) {
  const std::vector<CatalogueObject> catalogue = BoxCatalogue();
  PlacementOptions options;
  options.method = PlacementMethod::kSimple;
  options.objects_min = 16;
  options.objects_max = 16;
  options.area_x = 0.2;
  options.area_y = 0.2;
  const std::string message =
      ErrorMessage([&] { PlaceObjects(catalogue, options, TableOptions(), 0); });
  EXPECT_NE(message.find("objects_min"), std::string::npos) << message;
  EXPECT_NE(message.find("area_x"), std::string::npos) << message;
  options.objects_max = 4;
  EXPECT_NE(ErrorMessage([&] {
              PlaceObjects(catalogue, options, TableOptions(), 0);
            }).find("objects_max"),
            std::string::npos);
  options = PlacementOptions();
  options.area_x = 5.0;  // Checked for both methods.
  EXPECT_NE(
      ErrorMessage([&] { PlaceObjects(catalogue, options, TableOptions(), 0); }).find("area_x"),
      std::string::npos);
}

TEST(Catalogue, ObjectSetChoosesBuiltinsExtrasAndScansInTheGivenOrder) {
  ObjectSetOptions options;
  EXPECT_EQ(MakeCatalogue(options).size(), 21u);
  options.extras = true;
  options.ids = {22, 13, 2};
  std::vector<CatalogueObject> catalogue = MakeCatalogue(options);
  ASSERT_EQ(catalogue.size(), 3u);
  EXPECT_EQ(catalogue[0].obj_id, 22);
  EXPECT_EQ(catalogue[1].obj_id, 13);
  EXPECT_EQ(catalogue[2].obj_id, 2);
  EXPECT_EQ(catalogue[2].name, "003_cracker_box");
  // A folder with one mesh: object 25, no symmetry, scaled to scan_size_cm.
  const std::string scans = testing_util::TestDir();
  mesh::WriteMesh(MakeBox(2.0, 1.0, 0.5), scans + "/brick.ply");
  options.scans = scans;
  options.scan_size_cm = 8;
  options.ids = {25, 13};
  catalogue = MakeCatalogue(options);
  ASSERT_EQ(catalogue.size(), 2u);
  EXPECT_EQ(catalogue[0].obj_id, 25);
  EXPECT_EQ(catalogue[0].name, "brick");
  EXPECT_TRUE(catalogue[0].symmetry.empty());
  const Eigen::Vector3d extent = catalogue[0].mesh.vertices.rowwise().maxCoeff() -
                                 catalogue[0].mesh.vertices.rowwise().minCoeff();
  EXPECT_NEAR(extent.maxCoeff(), 0.08, 1e-6);
  EXPECT_NEAR(extent.minCoeff(), 0.02, 1e-6);
}

TEST(Catalogue, BadObjectSetsNameTheKey) {
  ObjectSetOptions options;
  options.ids = {99};
  EXPECT_ERROR_NAMING(MakeCatalogue(options), "objects.ids: no object 99");
  options.ids = {22};  // An extra, not asked for.
  EXPECT_ERROR_NAMING(MakeCatalogue(options), "objects.extras");
  options.ids = {2, 2};
  EXPECT_ERROR_NAMING(MakeCatalogue(options), "twice");
  options.ids = {};
  options.scan_size_cm = 30;
  EXPECT_ERROR_NAMING(MakeCatalogue(options), "objects.scan_size_cm");
  options.scan_size_cm = 12;
  options.scans = testing_util::TestDir();  // Empty folder.
  EXPECT_ERROR_NAMING(MakeCatalogue(options), options.scans);
}

Eigen::Vector3d CameraCentre(const geometry::Rigid3d& cam_from_world) {
  return cam_from_world.Inverse().translation();
}

TEST(Rigs, FixCamLooksAtTheTableCentreWithExactPoses) {
  RigOptions options;
  options.type = RigType::kFixCam;
  const std::vector<RigCamera> a = MakeRig(options, 1), b = MakeRig(options, 2);
  ASSERT_EQ(a.size(), 3u);
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].cam_from_world.ToMatrix4(), a[k].annotated_cam_from_world.ToMatrix4());
    EXPECT_EQ(a[k].cam_from_world.ToMatrix4(), b[k].cam_from_world.ToMatrix4());  // Fixed.
    EXPECT_TRUE(geometry::IsRotationMatrix(a[k].cam_from_world.rotation(), 1e-9));
    const Eigen::Vector3d centre = CameraCentre(a[k].cam_from_world);
    EXPECT_NEAR(centre.norm(), options.distance_m, 1e-9);
    EXPECT_NEAR(std::asin(centre.z() / centre.norm()) * 180 / M_PI, options.elevation_deg, 1e-9);
    // The table centre is straight ahead; world up is image up (−y).
    const Eigen::Vector3d origin = a[k].cam_from_world * Eigen::Vector3d(0, 0, 0);
    EXPECT_NEAR(origin.x(), 0, 1e-9);
    EXPECT_NEAR(origin.y(), 0, 1e-9);
    EXPECT_NEAR(origin.z(), options.distance_m, 1e-9);
    EXPECT_LT((a[k].cam_from_world.rotation() * Eigen::Vector3d::UnitZ()).y(), 0);
  }
  const double angle =
      std::acos(CameraCentre(a[0].cam_from_world)
                    .head<2>()
                    .normalized()
                    .dot(CameraCentre(a[1].cam_from_world).head<2>().normalized()));
  EXPECT_NEAR(angle * 180 / M_PI, 120, 1e-6);
}

TEST(Rigs, WiggleCamAnnotatesInaccuratePoses) {
  RigOptions options;
  options.type = RigType::kWiggleCam;
  const std::vector<RigCamera> a = MakeRig(options, 5), b = MakeRig(options, 5),
                               c = MakeRig(options, 6);
  ASSERT_EQ(a.size(), 3u);
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].cam_from_world.ToMatrix4(), b[k].cam_from_world.ToMatrix4());  // Seeded.
    EXPECT_NE(a[k].cam_from_world.ToMatrix4(), c[k].cam_from_world.ToMatrix4());
    const Eigen::Vector3d error =
        CameraCentre(a[k].cam_from_world) - CameraCentre(a[k].annotated_cam_from_world);
    EXPECT_GT(error.norm(), 1e-4);
    EXPECT_LE(error.cwiseAbs().maxCoeff(), options.wiggle_position_m + 1e-12);
    const double angle = geometry::RotationAngleDegrees(a[k].cam_from_world.rotation(),
                                                        a[k].annotated_cam_from_world.rotation());
    EXPECT_LE(angle, options.wiggle_rotation_deg + 1e-9);
  }
}

TEST(Rigs, SymMovCamOneCameraPerQuadrant) {
  RigOptions options;
  options.type = RigType::kSymMovCam;
  const std::vector<RigCamera> a = MakeRig(options, 11), b = MakeRig(options, 12);
  ASSERT_EQ(a.size(), 4u);
  for (int q = 0; q < 4; ++q) {
    const Eigen::Vector3d centre = CameraCentre(a[q].cam_from_world);
    double azimuth = std::atan2(centre.y(), centre.x()) * 180 / M_PI;
    if (azimuth < 0) azimuth += 360;
    EXPECT_GE(azimuth, 90.0 * q - 8);  // The look-at jitter moves the centre slightly.
    EXPECT_LT(azimuth, 90.0 * (q + 1) + 8);
    EXPECT_GT(centre.z(), options.min_height_m);
    EXPECT_NE(a[q].cam_from_world.ToMatrix4(), b[q].cam_from_world.ToMatrix4());  // Moving.
    EXPECT_EQ(a[q].cam_from_world.ToMatrix4(), a[q].annotated_cam_from_world.ToMatrix4());
  }
}

TEST(Rigs, CameraBelowTheTableIsAnErrorNamingTheKey) {
  RigOptions options;
  options.elevation_deg = -20;
  std::string message = ErrorMessage([&] { MakeRig(options, 0); });
  EXPECT_NE(message.find("elevation_deg"), std::string::npos) << message;
  EXPECT_NE(message.find("below the table"), std::string::npos) << message;
  options = RigOptions();
  options.type = RigType::kSymMovCam;
  options.min_elevation_deg = -30;
  options.max_elevation_deg = -10;
  message = ErrorMessage([&] { MakeRig(options, 0); });
  EXPECT_NE(message.find("min_elevation_deg"), std::string::npos) << message;
  message = ErrorMessage([&] { ParseRigType("ringcam"); });
  EXPECT_NE(message.find("--rig"), std::string::npos) << message;
  EXPECT_EQ(ParseRigType("WiggleCam"), RigType::kWiggleCam);
}

}  // namespace
}  // namespace symfm6d::render
