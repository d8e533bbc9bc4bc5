#include "symfm6d/io/bop.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>

#include "tests/io/io_test_util.h"
#include "tests/testing/eigen_matchers.h"

namespace symfm6d::io {
namespace {

using geometry::Rigid3d;
using nlohmann::json;
using symfm6d::testing::EigenNear;
using testing_util::ExpectErrorWith;
using testing_util::TestDir;
using testing_util::WriteText;

std::vector<double> RowMajor(const Eigen::Matrix3d& R) {
  return {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
}

std::vector<double> Vec(const Eigen::Vector3d& t) { return {t.x(), t.y(), t.z()}; }

// cam_from_world of image i (metres) of the test scene.
Rigid3d CamFromWorld(int i) {
  return Rigid3d::AxisAngle(Eigen::Vector3d(0.2, 1, 0.1 * i), 0.3 * i) *
         Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05 * i, -0.1, 0.7));
}

Rigid3d CamFromObj(int k) {
  return Rigid3d(Eigen::AngleAxisd(0.7 + k, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                 Eigen::Vector3d(0.01 * k, 0.02, 0.75));
}

struct SceneJson {
  json camera, gt, info;
};

// Images 0..2 have camera poses, image 3 has none. Two objects per image.
SceneJson ExampleJson() {
  SceneJson s;
  for (int im = 0; im < 4; ++im) {
    json camera = {{"cam_K", {1066.778, 0, 312.9869, 0, 1067.487, 241.3109, 0, 0, 1}},
                   {"depth_scale", 0.1}};
    if (im < 3) {
      camera["cam_R_w2c"] = RowMajor(CamFromWorld(im).rotation());
      camera["cam_t_w2c"] = Vec(CamFromWorld(im).translation() * 1000.0);
    }
    s.camera[std::to_string(im)] = camera;
    json gts = json::array(), infos = json::array();
    for (int k = 0; k < 2; ++k) {
      gts.push_back({{"obj_id", 5 + k},
                     {"cam_R_m2c", RowMajor(CamFromObj(k).rotation())},
                     {"cam_t_m2c", Vec(CamFromObj(k).translation() * 1000.0)}});
      infos.push_back({{"bbox_obj", {1, 2, 3, 4}},
                       {"bbox_visib", {-1, -1, -1, -1}},
                       {"px_count_all", 100 + k},
                       {"px_count_valid", 90},
                       {"px_count_visib", 0},
                       {"visib_fract", 0.0}});
    }
    s.gt[std::to_string(im)] = gts;
    s.info[std::to_string(im)] = infos;
  }
  return s;
}

void WriteScene(const std::string& scene_dir, const SceneJson& s, bool images = true) {
  WriteText(scene_dir + "/scene_camera.json", s.camera.dump(1));
  WriteText(scene_dir + "/scene_gt.json", s.gt.dump(1));
  WriteText(scene_dir + "/scene_gt_info.json", s.info.dump(1));
  if (!images) return;
  std::filesystem::create_directories(scene_dir + "/rgb");
  std::filesystem::create_directories(scene_dir + "/depth");
  std::filesystem::create_directories(scene_dir + "/mask_visib");
  for (int im = 0; im < 4; ++im) {
    const std::string id = BopId(im);
    // Image 1 is a JPEG (as train_pbr), the others PNG.
    ASSERT_TRUE(cv::imwrite(scene_dir + "/rgb/" + id + (im == 1 ? ".jpg" : ".png"),
                            cv::Mat(24, 32, CV_8UC3, cv::Scalar(10, 100, 200))));
    ASSERT_TRUE(cv::imwrite(scene_dir + "/depth/" + id + ".png",
                            cv::Mat(24, 32, CV_16UC1, cv::Scalar(7500))));
    for (int k = 0; k < 2; ++k) {
      cv::Mat mask(24, 32, CV_8UC1, cv::Scalar(0));
      mask(cv::Rect(k, 0, 3, 3)).setTo(255);
      ASSERT_TRUE(cv::imwrite(scene_dir + "/mask_visib/" + id + "_" + BopId(k) + ".png", mask));
    }
  }
}

TEST(BopDataset, ReadsScenesAnnotationsAndImages) {
  const std::string root = TestDir();
  WriteScene(root + "/test/000048", ExampleJson());
  WriteScene(root + "/test/000050", ExampleJson(), /*images=*/false);
  std::filesystem::create_directories(root + "/test/not_a_scene");
  const BopDataset dataset(root, "test");
  EXPECT_EQ(dataset.SceneIds(), (std::vector<int>{48, 50}));
  EXPECT_EQ(dataset.SceneDir(48), (std::filesystem::path(root) / "test" / "000048").string());

  const BopScene scene = dataset.ReadScene(48);
  EXPECT_EQ(scene.scene_id(), 48);
  EXPECT_EQ(scene.ImageIds(), (std::vector<int>{0, 1, 2, 3}));
  const BopImage& image = scene.image(2);
  EXPECT_EQ(image.camera.fx, 1066.778);
  EXPECT_EQ(image.camera.cy, 241.3109);
  EXPECT_EQ(image.depth_scale, 0.1);
  ASSERT_EQ(image.gt.size(), 2u);
  EXPECT_EQ(image.gt[1].obj_id, 6);
  EXPECT_THAT(image.gt[1].cam_from_obj.ToMatrix4(), EigenNear(CamFromObj(1).ToMatrix4(), 1e-12));
  ASSERT_EQ(image.gt_info.size(), 2u);
  EXPECT_EQ(image.gt_info[1].px_count_all, 101);
  EXPECT_EQ(image.gt_info[0].px_count_valid, 90);
  EXPECT_EQ(image.gt_info[0].bbox_obj, Eigen::Vector4i(1, 2, 3, 4));
  EXPECT_EQ(image.gt_info[0].bbox_visib, Eigen::Vector4i(-1, -1, -1, -1));
  ASSERT_TRUE(image.world_from_cam.has_value());
  EXPECT_THAT(image.world_from_cam->ToMatrix4(),
              EigenNear(CamFromWorld(2).Inverse().ToMatrix4(), 1e-12));
  EXPECT_FALSE(scene.image(3).world_from_cam.has_value());

  const BopFrame frame = scene.ReadFrame(0);
  EXPECT_EQ(frame.color.at<cv::Vec3b>(1, 1), cv::Vec3b(200, 100, 10));
  // TV12: BOP ycbv 7500 × 0.1 = 750 mm.
  EXPECT_FLOAT_EQ(frame.depth.at<float>(3, 4) * 1000.f, 750.f);
  EXPECT_EQ(frame.camera.width, 32);
  EXPECT_EQ(frame.camera.height, 24);
  ASSERT_EQ(frame.masks_visib.size(), 2u);
  EXPECT_EQ(frame.masks_visib[1].at<uint8_t>(0, 1), 255);
  EXPECT_EQ(frame.masks_visib[1].at<uint8_t>(0, 0), 0);
  EXPECT_EQ(frame.annotation.gt.size(), 2u);

  EXPECT_EQ(scene.ColorPath(1).substr(scene.ColorPath(1).size() - 10), "000001.jpg");
  EXPECT_EQ(scene.ReadFrame(1, /*read_masks_visib=*/false).color.type(), CV_8UC3);
  ExpectErrorWith([&] { scene.image(7); }, {"no image 7"});
  EXPECT_NO_THROW(scene.CheckObjectIds({5, 6, 7}));
  ExpectErrorWith([&] { scene.CheckObjectIds({5}); },
                  {"scene_gt.json", "image 0", "gt 1", "unknown object id 6"});
  ExpectErrorWith([&] { BopDataset(root, "train_pbr"); }, {"train_pbr", "does not exist"});
}

TEST(BopScene, MultiViewGroups) {
  const std::string dir = TestDir() + "/000001";
  WriteScene(dir, ExampleJson(), /*images=*/false);
  const BopScene scene(dir, 1);
  EXPECT_EQ(scene.ImagesWithCameraPoses(), (std::vector<int>{0, 1, 2}));
  const std::vector<Rigid3d> cam0_from_cams = scene.Cam0FromCams({2, 0, 1});
  ASSERT_EQ(cam0_from_cams.size(), 3u);
  EXPECT_THAT(cam0_from_cams[0].ToMatrix4(), EigenNear(Eigen::Matrix4d::Identity(), 1e-12));
  // T_b←a = T_w2c(b) · T_w2c(a)⁻¹ (formats_metrics.md §5), with b = image 2, a = image 1.
  EXPECT_THAT(cam0_from_cams[2].ToMatrix4(),
              EigenNear((CamFromWorld(2) * CamFromWorld(1).Inverse()).ToMatrix4(), 1e-12));
  // A world point seen by both cameras lands at the same place in camera 0's frame.
  const Eigen::Vector3d world(0.1, -0.2, 0.3);
  EXPECT_THAT(cam0_from_cams[1] * (CamFromWorld(0) * world),
              EigenNear(CamFromWorld(2) * world, 1e-12));
  ExpectErrorWith([&] { scene.Cam0FromCams({0, 3}); }, {"image 3", "cam_R_w2c"});
  ExpectErrorWith([&] { scene.Cam0FromCams({0, 9}); }, {"no image 9"});
}

// Writes `s` to a fresh scene folder and expects the scene to be rejected with `parts`.
void ExpectSceneError(const SceneJson& s, const std::vector<std::string>& parts) {
  static int counter = 0;
  const std::string dir = TestDir() + "/case" + std::to_string(counter++);
  WriteScene(dir, s, /*images=*/false);
  ExpectErrorWith([&] { BopScene(dir, 0); }, parts);
}

TEST(BopScene, MalformedJsonNamesFileImageAndKey) {
  SceneJson s = ExampleJson();
  s.camera["2"].erase("cam_K");
  ExpectSceneError(s, {"scene_camera.json", "image 2", "'cam_K'", "missing"});

  s = ExampleJson();
  s.camera["1"]["cam_K"] = "1066 0 312";
  ExpectSceneError(s, {"scene_camera.json", "image 1", "'cam_K'", "array", "string"});

  s = ExampleJson();
  s.camera["1"]["cam_K"] = {1, 2, 3};
  ExpectSceneError(s, {"scene_camera.json", "image 1", "'cam_K'", "expected 9 numbers, got 3"});

  s = ExampleJson();
  s.camera["0"]["depth_scale"] = "0.1";
  ExpectSceneError(s, {"scene_camera.json", "image 0", "'depth_scale'", "expected a number"});

  s = ExampleJson();
  s.camera["0"].erase("depth_scale");
  ExpectSceneError(s, {"scene_camera.json", "image 0", "'depth_scale'", "missing"});

  s = ExampleJson();
  s.camera["1"].erase("cam_t_w2c");
  ExpectSceneError(s, {"scene_camera.json", "image 1", "'cam_t_w2c'", "missing"});

  s = ExampleJson();
  s.camera["1"]["cam_R_w2c"] = {1, 0, 0, 0, 1, 0, 0, 0, 2};
  ExpectSceneError(s, {"scene_camera.json", "image 1", "'cam_R_w2c'"});

  s = ExampleJson();
  s.camera["x1"] = s.camera["1"];
  ExpectSceneError(s, {"scene_camera.json", "'x1'", "not an image id"});

  s = ExampleJson();
  s.gt["3"][1]["cam_R_m2c"] = {1, 0.1, 0, 0, 1, 0, 0, 0, 1};
  ExpectSceneError(s, {"scene_gt.json", "image 3", "gt 1", "'cam_R_m2c'"});

  s = ExampleJson();
  s.gt["3"][0].erase("obj_id");
  ExpectSceneError(s, {"scene_gt.json", "image 3", "gt 0", "'obj_id'", "missing"});

  s = ExampleJson();
  s.gt["2"][0]["obj_id"] = 1.5;
  ExpectSceneError(s, {"scene_gt.json", "image 2", "'obj_id'", "integer"});

  s = ExampleJson();
  s.gt["2"][0]["cam_t_m2c"] = {0, 0};
  ExpectSceneError(s, {"scene_gt.json", "image 2", "'cam_t_m2c'", "expected 3 numbers"});

  s = ExampleJson();
  s.gt["9"] = s.gt["1"];
  ExpectSceneError(s, {"scene_gt.json", "image 9", "not in scene_camera.json"});

  s = ExampleJson();
  s.info["1"].erase(1);
  ExpectSceneError(s, {"scene_gt_info.json", "image 1", "1 records", "2 annotations"});

  s = ExampleJson();
  s.info.erase("2");
  ExpectSceneError(s, {"scene_gt_info.json", "image 2", "missing", "2 annotations"});

  s = ExampleJson();
  s.info["0"][1].erase("visib_fract");
  ExpectSceneError(s, {"scene_gt_info.json", "image 0", "gt 1", "'visib_fract'", "missing"});

  s = ExampleJson();
  s.info["0"][0]["bbox_obj"] = {1, 2, 3};
  ExpectSceneError(s, {"scene_gt_info.json", "image 0", "gt 0", "'bbox_obj'"});

  // Integers beyond int's range (found by fuzz_bop_scene; the cast was undefined behaviour).
  s = ExampleJson();
  s.gt["2"][0]["obj_id"] = 1e20;
  ExpectSceneError(s, {"scene_gt.json", "image 2", "'obj_id'", "out of range"});

  s = ExampleJson();
  s.info["0"][0]["px_count_all"] = -3e12;
  ExpectSceneError(s, {"scene_gt_info.json", "image 0", "'px_count_all'", "out of range"});

  s = ExampleJson();
  s.info["0"][0]["bbox_visib"] = {0, 0, 1e10, 4};
  ExpectSceneError(s, {"scene_gt_info.json", "image 0", "gt 0", "'bbox_visib'", "range"});

  const std::string dir = TestDir() + "/broken";
  WriteScene(dir, ExampleJson(), false);
  WriteText(dir + "/scene_gt.json", "{\"0\": [");
  ExpectErrorWith([&] { BopScene(dir, 0); }, {"scene_gt.json", "not valid JSON"});
  std::filesystem::remove(dir + "/scene_camera.json");
  ExpectErrorWith([&] { BopScene(dir, 0); }, {"scene_camera.json", "does not exist"});
}

// As LM-O's scene_gt.json: rotations stored with six decimals and up to 1e-2 from orthonormal.
// They are projected onto the nearest rotation and counted; what cannot be a rotation (0.1 away,
// a reflection) is refused naming the file, the image and the gt index.
TEST(BopScene, RoundedRotationsAreProjectedAndCounted) {
  auto rounded = [](Eigen::Matrix3d R, int row, int col, double perturbation) {
    R(row, col) += perturbation;
    std::vector<double> v = RowMajor(R);
    for (double& x : v) x = std::round(x * 1e6) / 1e6;
    return v;
  };
  SceneJson s = ExampleJson();
  s.gt["0"][0]["cam_R_m2c"] = rounded(CamFromObj(0).rotation(), 0, 1, 1e-3);
  s.gt["1"][1]["cam_R_m2c"] = rounded(CamFromObj(1).rotation(), 2, 2, 1e-2);
  s.camera["2"]["cam_R_w2c"] = rounded(CamFromWorld(2).rotation(), 1, 0, 1e-3);
  const std::string dir = TestDir() + "/rounded";
  WriteScene(dir, s, /*images=*/false);
  const BopScene scene(dir, 0);
  EXPECT_EQ(scene.rotation_repairs().read, 3 + 8);  // 3 camera poses, 8 annotations.
  EXPECT_EQ(scene.rotation_repairs().projected, 3);
  EXPECT_GT(scene.rotation_repairs().max_deviation, 5e-3);
  for (int im : {0, 1}) {
    for (const BopGt& gt : scene.image(im).gt) {
      const Eigen::Matrix3d& R = gt.cam_from_obj.rotation();
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    }
  }
  EXPECT_LT((scene.image(1).gt[1].cam_from_obj.rotation() - CamFromObj(1).rotation())
                .cwiseAbs()
                .maxCoeff(),
            1e-2);

  s = ExampleJson();
  s.gt["1"][1]["cam_R_m2c"] = rounded(CamFromObj(1).rotation(), 0, 0, 0.1);
  ExpectSceneError(s, {"scene_gt.json", "image 1", "gt 1", "'cam_R_m2c'", "not a rotation"});
  s = ExampleJson();
  Eigen::Matrix3d reflection = CamFromObj(0).rotation();
  reflection.row(2) *= -1;
  s.gt["2"][0]["cam_R_m2c"] = RowMajor(reflection);
  ExpectSceneError(s, {"scene_gt.json", "image 2", "gt 0", "'cam_R_m2c'", "det = -1"});
}

TEST(BopScene, BadImagesNameTheFile) {
  const std::string dir = TestDir() + "/000002";
  WriteScene(dir, ExampleJson());
  ASSERT_TRUE(
      cv::imwrite(dir + "/mask_visib/000000_000001.png", cv::Mat(12, 32, CV_8UC1, cv::Scalar(0))));
  const BopScene scene(dir, 2);
  ExpectErrorWith([&] { scene.ReadFrame(0); }, {"000000_000001.png", "32x12", "differ in size"});
  EXPECT_NO_THROW(scene.ReadFrame(0, /*read_masks_visib=*/false));
  std::filesystem::remove(dir + "/depth/000003.png");
  ExpectErrorWith([&] { scene.ReadFrame(3); }, {"depth image of image 3", "not found"});
  ASSERT_TRUE(cv::imwrite(dir + "/depth/000002.png", cv::Mat(24, 32, CV_8UC1, cv::Scalar(3))));
  ExpectErrorWith([&] { scene.ReadFrame(2); }, {"depth/000002.png", "16-bit"});
}

}  // namespace
}  // namespace symfm6d::io
