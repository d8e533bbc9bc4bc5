#include "symfm6d/render/bop_writer.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/symmetry.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/mesh/mesh_io.h"
#include "symfm6d/render/generator.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "tests/render/render_test_util.h"

namespace symfm6d::render {
namespace {

namespace fs = std::filesystem;

// Three small built-in objects: a can, a box and the (symmetric) bowl.
const std::vector<CatalogueObject>& SmallCatalogue() {
  static const std::vector<CatalogueObject> catalogue = [] {
    mesh::BuiltinOptions options;
    options.segments = 24;
    options.texture_size = 64;
    std::vector<CatalogueObject> objects;
    for (int id : {1, 3, 13}) {
      mesh::BuiltinObject object = mesh::BuiltinObjectById(id, options);
      objects.push_back(MakeCatalogueObject(object.id, object.name, std::move(object.mesh),
                                            std::move(object.symmetry)));
    }
    return objects;
  }();
  return catalogue;
}

SceneOptions TinyOptions(RigType rig) {
  SceneOptions options;
  options.width = 160;
  options.height = 120;
  options.placement.objects_min = 3;
  options.placement.objects_max = 3;
  options.placement.area_x = 0.4;
  options.placement.area_y = 0.4;
  options.rig.type = rig;
  return options;
}

void ExpectNearPose(const geometry::Rigid3d& a, const geometry::Rigid3d& b, double tolerance) {
  EXPECT_LT((a.ToMatrix4() - b.ToMatrix4()).cwiseAbs().maxCoeff(), tolerance)
      << a.ToMatrix4() << "\nvs\n"
      << b.ToMatrix4();
}

TEST(Generator, GroundTruthIsConsistentWithTheImages) {
  const SceneOptions options = TinyOptions(RigType::kFixCam);
  const SceneAssets assets = MakeSceneAssets(options);
  const SyntheticScene scene = GenerateScene(SmallCatalogue(), assets, options, 7);
  ASSERT_EQ(scene.objects.size(), 3u);
  ASSERT_EQ(scene.views.size(), 3u);
  int visible_objects = 0;
  for (const SceneView& view : scene.views) {
    ASSERT_EQ(view.objects.size(), 3u);
    EXPECT_GT(cv::countNonZero(view.depth > 0), 0.5 * view.depth.total());  // Table in view.
    for (size_t k = 0; k < view.objects.size(); ++k) {
      const ObjectView& object = view.objects[k];
      const int instance_pixels = cv::countNonZero(view.instance == static_cast<int>(k));
      // Every pixel the object wins in the render is in its visible mask and its full mask.
      const cv::Mat won = view.instance == static_cast<int>(k);
      EXPECT_EQ(cv::countNonZero(won & ~object.mask_visib), 0);
      EXPECT_EQ(cv::countNonZero(object.mask_visib & ~object.mask), 0);
      EXPECT_EQ(cv::countNonZero(object.mask_visib), object.info.px_count_visib);
      EXPECT_GE(object.info.px_count_visib, instance_pixels);
      EXPECT_LE(object.info.px_count_visib, object.info.px_count_all);
      EXPECT_EQ(object.info.px_count_valid, cv::countNonZero(object.mask));  // No noise.
      if (object.info.px_count_visib > 0) {
        ++visible_objects;
        EXPECT_NEAR(object.info.visib_fract,
                    static_cast<double>(object.info.px_count_visib) / object.info.px_count_all,
                    1e-12);
        const cv::Rect box = cv::boundingRect(object.mask_visib);
        EXPECT_EQ(object.info.bbox_visib,
                  Eigen::Vector4i(box.x, box.y, box.width - 1, box.height - 1));
      }
      ExpectNearPose(object.cam_from_obj, view.cam_from_world * scene.objects[k].world_from_obj,
                     1e-12);
    }
  }
  EXPECT_GT(visible_objects, 6);
}

TEST(Generator, DeterministicForASeed) {
  const SceneOptions options = TinyOptions(RigType::kSymMovCam);
  const SceneAssets assets = MakeSceneAssets(options);
  const SyntheticScene a = GenerateScene(SmallCatalogue(), assets, options, 3);
  const SyntheticScene b = GenerateScene(SmallCatalogue(), assets, options, 3);
  const SyntheticScene c = GenerateScene(SmallCatalogue(), assets, options, 4);
  ASSERT_EQ(a.views.size(), 4u);
  for (size_t v = 0; v < a.views.size(); ++v) {
    EXPECT_EQ(cv::norm(a.views[v].rgb, b.views[v].rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(a.views[v].depth, b.views[v].depth, cv::NORM_INF), 0.0);
  }
  EXPECT_GT(cv::norm(a.views[0].rgb, c.views[0].rgb, cv::NORM_L1), 0.0);
}

TEST(Generator, DepthNoiseGrowsWithDepthAndDropsEdges) {
  cv::Mat depth(100, 100, CV_32FC1, cv::Scalar(2.0f));
  depth(cv::Rect(0, 0, 50, 100)).setTo(1.0f);
  cv::Mat noisy = depth.clone();
  DepthNoiseOptions options;
  options.enabled = true;
  options.edge_dropout = 1.0;
  ApplyDepthNoise(noisy, options, 1);
  cv::Scalar mean_near, sd_near, mean_far, sd_far;
  cv::meanStdDev(noisy(cv::Rect(0, 0, 40, 100)) - 1.0f, mean_near, sd_near);
  cv::meanStdDev(noisy(cv::Rect(60, 0, 40, 100)) - 2.0f, mean_far, sd_far);
  EXPECT_NEAR(sd_near[0], 0.0015, 0.0002);
  EXPECT_NEAR(sd_far[0], 0.006, 0.0006);
  EXPECT_EQ(noisy.at<float>(50, 49), 0.0f);  // The depth edge is dropped.
  EXPECT_EQ(noisy.at<float>(50, 50), 0.0f);
}

TEST(BopWriter, ScenesReadBackThroughBopDataset) {
  const std::string dir = testing_util::TestDir();
  const SceneOptions options = TinyOptions(RigType::kWiggleCam);
  const SceneAssets assets = MakeSceneAssets(options);
  const BopWriteOptions write_options;
  WriteBopModels(dir, SmallCatalogue());
  WriteBopCameraJson(dir, options.Camera(), write_options.depth_scale);
  std::vector<SyntheticScene> scenes;
  for (int scene_id = 0; scene_id < 2; ++scene_id) {
    scenes.push_back(GenerateScene(SmallCatalogue(), assets, options, 100 + scene_id));
    BopWriteOptions scene_options = write_options;
    scene_options.bilevel_masks = scene_id == 1;  // Both mask encodings read back the same.
    WriteBopScene(dir, "train", scene_id, scenes.back(), scene_options);
  }

  // Models: the PLY files and models_info.json (with the bowl's continuous symmetry).
  const std::map<int, geometry::BopModelInfo> infos =
      geometry::ReadBopModelsInfo(dir + "/models/models_info.json");
  ASSERT_EQ(infos.size(), 3u);
  EXPECT_FALSE(infos.at(13).symmetry.continuous.empty());
  for (const CatalogueObject& object : SmallCatalogue()) {
    const mesh::Mesh read =
        mesh::ReadBopPly(dir + "/models/obj_" + io::BopId(object.obj_id) + ".ply");
    EXPECT_EQ(read.num_faces(), object.mesh.num_faces());
    const mesh::BoundingBox box = mesh::ComputeBoundingBox(read);
    EXPECT_NEAR(infos.at(object.obj_id).size_mm.x(), box.size().x() * 1000, 0.01);
  }

  const io::BopDataset dataset(dir, "train");
  ASSERT_EQ(dataset.SceneIds(), (std::vector<int>{0, 1}));
  for (int scene_id = 0; scene_id < 2; ++scene_id) {
    const SyntheticScene& scene = scenes[scene_id];
    const io::BopScene bop = dataset.ReadScene(scene_id);
    bop.CheckObjectIds({1, 3, 13});
    ASSERT_EQ(bop.ImageIds(), (std::vector<int>{0, 1, 2}));
    // WiggleCam: the annotated poses differ from the true ones, which are kept aside.
    const io::BopScene true_poses = [&] {
      // Read scene_camera_true.json through the same reader in a scratch folder.
      const fs::path scratch = fs::path(dir) / "true" / "train" / io::BopId(scene_id);
      fs::create_directories(scratch);
      fs::copy_file(fs::path(bop.dir()) / "scene_camera_true.json", scratch / "scene_camera.json",
                    fs::copy_options::overwrite_existing);
      return io::BopScene(scratch.string(), scene_id);
    }();
    for (int im : bop.ImageIds()) {
      const SceneView& view = scene.views[im];
      const io::BopImage& image = bop.image(im);
      EXPECT_LT((image.camera.K() - view.camera.K()).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_DOUBLE_EQ(image.depth_scale, 0.1);
      ASSERT_TRUE(image.world_from_cam.has_value());
      ExpectNearPose(image.world_from_cam->Inverse(), view.annotated_cam_from_world, 1e-9);
      ExpectNearPose(true_poses.image(im).world_from_cam->Inverse(), view.cam_from_world, 1e-9);
      EXPECT_GT((view.cam_from_world.ToMatrix4() - view.annotated_cam_from_world.ToMatrix4())
                    .cwiseAbs()
                    .maxCoeff(),
                1e-4);
      ASSERT_EQ(image.gt.size(), scene.objects.size());
      ASSERT_EQ(image.gt_info.size(), scene.objects.size());
      const io::BopFrame frame = bop.ReadFrame(im);
      EXPECT_EQ(cv::norm(frame.color, view.rgb, cv::NORM_INF), 0.0);
      cv::Mat valid = view.depth > 0;
      EXPECT_LT(cv::norm(frame.depth, view.depth, cv::NORM_INF, valid), 0.5e-4 + 1e-7);  // 0.05 mm.
      for (size_t gt = 0; gt < image.gt.size(); ++gt) {
        const ObjectView& object = view.objects[gt];
        EXPECT_EQ(image.gt[gt].obj_id, object.obj_id);
        ExpectNearPose(image.gt[gt].cam_from_obj, object.cam_from_obj, 1e-9);
        const io::BopGtInfo& info = image.gt_info[gt];
        EXPECT_EQ(info.bbox_obj, object.info.bbox_obj);
        EXPECT_EQ(info.bbox_visib, object.info.bbox_visib);
        EXPECT_EQ(info.px_count_all, object.info.px_count_all);
        EXPECT_EQ(info.px_count_valid, object.info.px_count_valid);
        EXPECT_EQ(info.px_count_visib, object.info.px_count_visib);
        EXPECT_NEAR(info.visib_fract, object.info.visib_fract, 1e-12);
        EXPECT_EQ(cv::countNonZero(frame.masks_visib[gt]), info.px_count_visib);
        const cv::Mat mask = io::ReadMaskPng(bop.MaskPath(im, static_cast<int>(gt)));
        EXPECT_EQ(cv::norm(mask, object.mask, cv::NORM_INF), 0.0);
        EXPECT_LE(cv::countNonZero(mask), info.px_count_all);
      }
    }
  }
}

TEST(BopWriter, InterruptedScenesAreRedoneAndCompleteOnesKept) {
  const std::string dir = testing_util::TestDir();
  const SceneOptions options = TinyOptions(RigType::kFixCam);
  const SyntheticScene scene =
      GenerateScene(SmallCatalogue(), MakeSceneAssets(options), options, 1);
  WriteBopScene(dir, "train", 0, scene);
  // A stale temporary folder, as a killed run leaves it.
  fs::create_directories(fs::path(dir) / "train" / ".000001.tmp" / "rgb");
  EXPECT_TRUE(BopSceneExists(dir, "train", 0));
  EXPECT_FALSE(BopSceneExists(dir, "train", 1));
  EXPECT_EQ(io::BopDataset(dir, "train").SceneIds(), std::vector<int>{0});  // Not a scene yet.
  EXPECT_EQ(RemoveStaleSceneTemporaries(dir, "train"), 1);
  EXPECT_FALSE(fs::exists(fs::path(dir) / "train" / ".000001.tmp"));
  EXPECT_THROW(WriteBopScene(dir, "train", 0, scene), core::Error);  // Never overwritten.
  WriteBopScene(dir, "train", 1, scene);
  EXPECT_EQ(io::BopDataset(dir, "train").SceneIds(), (std::vector<int>{0, 1}));
  // FixCam: exact poses, no scene_camera_true.json.
  EXPECT_FALSE(fs::exists(fs::path(BopSceneDir(dir, "train", 1)) / "scene_camera_true.json"));
}

std::string ConfigError(const std::string& yaml) {
  SceneOptions options;
  try {
    ParseSceneConfig(yaml, "test.yaml", options);
  } catch (const core::Error& error) {
    return error.what();
  }
  return "";
}

TEST(SceneConfig, DefaultFileParsesAndKeysApply) {
  SceneOptions options;
  LoadSceneConfig(std::string(SYMFM6D_SOURCE_DIR) + "/configs/generate/default.yaml", options);
  const SceneOptions defaults;
  EXPECT_EQ(options.width, defaults.width);
  EXPECT_EQ(options.placement.objects_max, defaults.placement.objects_max);
  EXPECT_EQ(options.rig.type, RigType::kFixCam);
  ParseSceneConfig(
      "width: 160\nrig: {type: symmovcam, min_distance_m: 0.5}\n"
      "placement: {objects_min: 2, objects_max: 4}\nnoise: {enabled: true}\n",
      "inline", options);
  EXPECT_EQ(options.width, 160);
  EXPECT_EQ(options.rig.type, RigType::kSymMovCam);
  EXPECT_DOUBLE_EQ(options.rig.min_distance_m, 0.5);
  EXPECT_EQ(options.placement.objects_max, 4);
  EXPECT_TRUE(options.noise.enabled);
  ParseSceneConfig("objects: {extras: true, ids: [22, 2], scans: data/scans, scan_size_cm: 8}",
                   "inline", options);
  EXPECT_TRUE(options.objects.extras);
  EXPECT_EQ(options.objects.ids, (std::vector<int>{22, 2}));
  EXPECT_EQ(options.objects.scans, "data/scans");
  EXPECT_DOUBLE_EQ(options.objects.scan_size_cm, 8);
}

TEST(SceneConfig, BadKeysAndValuesAreNamed) {
  EXPECT_NE(ConfigError("placement: {objets_max: 3}").find("placement.objets_max"),
            std::string::npos);
  EXPECT_NE(ConfigError("width: wide").find("'width'"), std::string::npos);
  EXPECT_NE(ConfigError("rig: {type: ringcam}").find("ringcam"), std::string::npos);
  const std::string below = ConfigError("rig: {elevation_deg: -30}");
  EXPECT_NE(below.find("elevation_deg"), std::string::npos) << below;
  EXPECT_NE(ConfigError("placement: {objects_min: 9, objects_max: 3}").find("objects_max"),
            std::string::npos);
  EXPECT_NE(ConfigError("objects: {scan: x}").find("objects.scan'"), std::string::npos);
  EXPECT_NE(ConfigError("objects: {ids: 3}").find("objects.ids"), std::string::npos);
  EXPECT_NE(ConfigError("objects: {scan_size_cm: 30}").find("objects.scan_size_cm"),
            std::string::npos);
}

TEST(BopWriter, DepthUnits) {
  cv::Mat depth(1, 4, CV_32FC1);
  depth.at<float>(0, 0) = 0.0f;
  depth.at<float>(0, 1) = 0.75f;
  depth.at<float>(0, 2) = 6.5535f;
  depth.at<float>(0, 3) = 7.0f;
  DepthUnitCounts counts;
  const cv::Mat raw = DepthToUint16(depth, 1000.0 / 0.1, nullptr, &counts);
  EXPECT_EQ(raw.at<uint16_t>(0, 0), 0);
  EXPECT_EQ(raw.at<uint16_t>(0, 1), 7500);
  EXPECT_EQ(raw.at<uint16_t>(0, 2), 65535);
  EXPECT_EQ(raw.at<uint16_t>(0, 3), 0);  // Beyond the range: unmeasurable.
  EXPECT_EQ(counts.valid, 3);
  EXPECT_EQ(counts.lost, 1);
  // Along the ray: pixel (3, 0) of a camera with fx = 4 at cx = 0, cy = 0 is 3/4 of fx off the
  // axis, so the stored value is z / sqrt(1 + 9/16) = 0.8 z.
  geometry::PinholeCamera camera;
  camera.fx = camera.fy = 4;
  camera.cx = camera.cy = 0;
  depth.at<float>(0, 3) = 1.0f;
  const cv::Mat along_ray = DepthToUint16(depth, 1000.0, &camera);
  EXPECT_EQ(along_ray.at<uint16_t>(0, 3), 800);
  EXPECT_EQ(along_ray.at<uint16_t>(0, 0), 0);
}

}  // namespace
}  // namespace symfm6d::render
