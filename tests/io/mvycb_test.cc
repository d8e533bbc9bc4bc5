#include "symfm6d/io/mvycb.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "tests/io/io_test_util.h"
#include "tests/testing/eigen_matchers.h"

namespace symfm6d::io {
namespace {

using geometry::Rigid3d;
using symfm6d::testing::EigenNear;
using testing_util::ExpectErrorWith;
using testing_util::TestDir;
using testing_util::WriteText;

const char kClasses[] = "002_master_chef_can\n003_cracker_box\n024_bowl\n";

std::string YamlMatrix(const Eigen::Matrix4d& m, bool flat = false) {
  std::ostringstream text;
  text.precision(17);
  text << "[";
  for (int r = 0; r < 4; ++r) {
    if (!flat) text << (r > 0 ? ", " : "") << "[";
    for (int c = 0; c < 4; ++c) text << ((c > 0 || (flat && r > 0)) ? ", " : "") << m(r, c);
    if (!flat) text << "]";
  }
  text << "]";
  return text.str();
}

// The OpenCV world_from_cam of frame f, and what the file stores for it (Blender axes).
Rigid3d WorldFromCam(int f) {
  return Rigid3d::AxisAngle(Eigen::Vector3d(0.3, 1, 0.2), 0.25 * (f - 49)) *
         Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1 * f - 5, 0.2, -0.9));
}
Eigen::Matrix4d BlenderCam(const Rigid3d& world_from_cam) {
  Eigen::Matrix4d m = world_from_cam.ToMatrix4();
  m.col(1) *= -1;
  m.col(2) *= -1;
  return m;
}

Rigid3d CamFromObj(int k) {
  return Rigid3d::AxisAngle(Eigen::Vector3d(1, 0.5, k), 0.4 + k) *
         Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.02 * k, -0.03, 0.6));
}
// What the file stores for an object: the pose with row 1 negated.
Eigen::Matrix4d StoredObject(const Rigid3d& cam_from_obj) {
  Eigen::Matrix4d m = cam_from_obj.ToMatrix4();
  m.row(1) *= -1;
  return m;
}

std::string PoseYaml(int f, bool flat = false) {
  return "cam: " + YamlMatrix(BlenderCam(WorldFromCam(f)), flat) +
         "\nframe: 7\nmaster_chef_can.001:\n  matrix: " + YamlMatrix(StoredObject(CamFromObj(0))) +
         "\n  in_frame: true\nbowl.004:\n  matrix: " +
         YamlMatrix(StoredObject(CamFromObj(1)), flat) + "\n  in_frame: false\n";
}

MvYcbClasses Classes() {
  MvYcbClasses classes;
  classes.names = {"002_master_chef_can", "003_cracker_box", "024_bowl"};
  return classes;
}

TEST(MvYcb, CameraAndClasses) {
  const geometry::PinholeCamera camera = SymMovCamCamera();
  EXPECT_EQ(camera.fx, 497.7778);
  EXPECT_EQ(camera.fy, 497.7778);
  EXPECT_EQ(camera.cx, 320);
  EXPECT_EQ(camera.cy, 240);
  EXPECT_EQ(camera.width, 640);
  EXPECT_EQ(camera.height, 480);

  const std::string path = TestDir() + "/classes_with_numbers.txt";
  WriteText(path, kClasses);
  const MvYcbClasses classes = ReadMvYcbClasses(path);
  EXPECT_EQ(classes.IdOf("bowl"), 3);
  EXPECT_EQ(classes.IdOf("024_bowl"), 3);
  EXPECT_EQ(classes.IdOf("master_chef_can"), 1);
  EXPECT_EQ(classes.IdOf("mug"), 0);
  EXPECT_EQ(MvYcbClasses::ShortName("061_foam_brick"), "foam_brick");
  EXPECT_EQ(MvYcbClasses::ShortName("foam_brick"), "foam_brick");
}

TEST(MvYcb, PoseYamlConvertsBlenderCameraAndNegatedRow) {
  const std::string dir = TestDir();
  for (const bool flat : {false, true}) {
    const std::string path = dir + (flat ? "/flat.yaml" : "/rows.yaml");
    WriteText(path, PoseYaml(52, flat));
    const MvYcbPose pose = ReadMvYcbPose(path, Classes());
    EXPECT_THAT(pose.world_from_cam.ToMatrix4(), EigenNear(WorldFromCam(52).ToMatrix4(), 1e-12));
    ASSERT_EQ(pose.objects.size(), 2u);
    EXPECT_EQ(pose.objects[0].key, "master_chef_can.001");
    EXPECT_EQ(pose.objects[0].name, "master_chef_can");
    EXPECT_EQ(pose.objects[0].cls_id, 1);
    EXPECT_TRUE(pose.objects[0].in_frame);
    EXPECT_EQ(pose.objects[1].cls_id, 3);
    EXPECT_FALSE(pose.objects[1].in_frame);
    EXPECT_THAT(pose.objects[1].cam_from_obj.ToMatrix4(),
                EigenNear(CamFromObj(1).ToMatrix4(), 1e-12));
  }
  // The Blender camera looks along its −z: a point in front of the OpenCV camera (+z) has
  // negative z in Blender camera coordinates.
  const Eigen::Matrix4d blender = BlenderCam(WorldFromCam(50));
  const Eigen::Vector3d in_front = WorldFromCam(50) * Eigen::Vector3d(0, 0, 1);
  const Eigen::Vector3d in_blender_cam =
      blender.topLeftCorner<3, 3>().transpose() * (in_front - blender.topRightCorner<3, 1>());
  EXPECT_NEAR(in_blender_cam.z(), -1.0, 1e-12);
}

TEST(MvYcb, MalformedPoseFilesNameFileAndKey) {
  const std::string dir = TestDir();
  const MvYcbClasses classes = Classes();
  const std::string cam = "cam: " + YamlMatrix(BlenderCam(WorldFromCam(50))) + "\n";
  const std::string object = YamlMatrix(StoredObject(CamFromObj(0)));
  auto expect = [&](const std::string& name, const std::string& text,
                    const std::vector<std::string>& parts) {
    const std::string path = dir + "/" + name + ".yaml";
    WriteText(path, text);
    std::vector<std::string> all = parts;
    all.push_back(path);
    ExpectErrorWith([&] { ReadMvYcbPose(path, classes); }, all);
  };
  expect("no_cam", "bowl.001:\n  matrix: " + object + "\n", {"'cam'", "missing"});
  expect("unknown", cam + "mug.001:\n  matrix: " + object + "\n",
         {"'mug.001'", "unknown object 'mug'"});
  expect("no_matrix", cam + "bowl.001:\n  in_frame: true\n", {"'bowl.001.matrix'", "missing"});
  expect("short", cam + "bowl.001:\n  matrix: [[1, 0, 0], [0, 1, 0]]\n",
         {"'bowl.001.matrix'", "4 rows"});
  expect("text",
         cam + "bowl.001:\n  matrix: [[1, 0, 0, 0], [0, a, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
         {"'bowl.001.matrix'", "'a' is not a number"});
  // A proper rotation stored without the negated row gives det −1 after the reference's negation.
  expect("reflection", cam + "bowl.001:\n  matrix: " + YamlMatrix(CamFromObj(0).ToMatrix4()) + "\n",
         {"'bowl.001.matrix'", "negating row 1"});
  expect("scaled_cam", "cam: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
         {"'cam'"});
  expect("invalid", "cam: [[1, 0\nbowl: {", {"not valid YAML"});
  ExpectErrorWith([&] { ReadMvYcbPose(dir + "/absent.yaml", classes); },
                  {"absent.yaml", "does not exist"});
}

TEST(MvYcb, DepthReverseCorrection) {
  const std::string path = TestDir() + "/depth0050.png";
  cv::Mat raw(480, 640, CV_16UC1, cv::Scalar(32768));
  raw.at<uint16_t>(10, 10) = 0;
  ASSERT_TRUE(cv::imwrite(path, raw));
  const geometry::PinholeCamera camera = SymMovCamCamera();
  const cv::Mat depth = ReadMvYcbDepth(path, camera);
  ASSERT_EQ(depth.type(), CV_32FC1);
  // At the principal point r = 0: 32768 / 65536 = 0.5 m.
  EXPECT_FLOAT_EQ(depth.at<float>(240, 320), 0.5f);
  EXPECT_EQ(depth.at<float>(10, 10), 0.f);
  // Pixel (u, v) = (0, 0): r = sqrt(320² + 240²) = 400 px; d = 0.5 / cos(arctan(400 / f)).
  EXPECT_FLOAT_EQ(depth.at<float>(0, 0),
                  static_cast<float>(0.5 / std::cos(std::atan(400.0 / 497.7778))));
  // Pixel (u, v) = (500, 100).
  const double r = std::hypot(500 - 320.0, 100 - 240.0);
  EXPECT_FLOAT_EQ(depth.at<float>(100, 500),
                  static_cast<float>(0.5 / std::cos(std::atan(r / 497.7778))));

  const std::string small = TestDir() + "/small.png";
  ASSERT_TRUE(cv::imwrite(small, cv::Mat(48, 64, CV_16UC1, cv::Scalar(1))));
  ExpectErrorWith([&] { ReadMvYcbDepth(small, camera); }, {small, "64x48", "640x480"});
}

// A SymMovCam root with sequence 7, frames 50..53.
std::string WriteDataset() {
  const std::string root = TestDir();
  WriteText(root + "/dataset_config/classes_with_numbers.txt", kClasses);
  WriteText(root + "/image_sets/train.txt", "sequence000000007\n12\ndata/sequence000000013/\n");
  WriteText(root + "/image_sets/val.txt", "seq\n");
  const std::string seq = root + "/data/sequence000000007";
  for (const char* sub : {"images", "depth", "segment", "poses"}) {
    std::filesystem::create_directories(seq + "/" + sub);
  }
  for (int f = 50; f < 54; ++f) {
    char name[32];
    std::snprintf(name, sizeof(name), "%04d", f);
    EXPECT_TRUE(cv::imwrite(seq + "/images/frame" + name + ".jpg",
                            cv::Mat(480, 640, CV_8UC3, cv::Scalar(20, 40, 60))));
    EXPECT_TRUE(cv::imwrite(seq + "/depth/depth" + name + ".png",
                            cv::Mat(480, 640, CV_16UC1, cv::Scalar(65536 / 4))));
    cv::Mat segment(480, 640, CV_8UC1, cv::Scalar(0));
    segment(cv::Rect(100, 100, 20, 20)).setTo(3);
    EXPECT_TRUE(cv::imwrite(seq + "/segment/segment" + name + ".png", segment));
    WriteText(seq + "/poses/pose" + name + ".yaml", PoseYaml(f));
  }
  return root;
}

TEST(MvYcbDataset, ReadsFramesGroupsAndSplits) {
  const std::string root = WriteDataset();
  const MvYcbDataset dataset(root);
  EXPECT_EQ(dataset.classes().names.size(), 3u);
  EXPECT_EQ(dataset.ColorPath(7, 50),
            (std::filesystem::path(root) / "data/sequence000000007/images/frame0050.jpg").string());
  EXPECT_EQ(dataset.PosePath(7, 51),
            (std::filesystem::path(root) / "data/sequence000000007/poses/pose0051.yaml").string());

  const MvYcbFrame frame = dataset.ReadFrame(7, 51);
  EXPECT_EQ(frame.sequence, 7);
  EXPECT_EQ(frame.frame, 51);
  EXPECT_EQ(frame.color.type(), CV_8UC3);
  EXPECT_NEAR(frame.color.at<cv::Vec3b>(5, 5)[0], 60, 3);
  EXPECT_FLOAT_EQ(frame.depth.at<float>(240, 320), 0.25f);
  EXPECT_EQ(frame.label.at<uint8_t>(110, 110), 3);
  EXPECT_EQ(frame.camera.fx, 497.7778);
  EXPECT_THAT(frame.pose.world_from_cam.ToMatrix4(),
              EigenNear(WorldFromCam(51).ToMatrix4(), 1e-12));

  const std::vector<std::vector<int>> groups = MvYcbViewGroups(3);
  EXPECT_EQ(groups, (std::vector<std::vector<int>>{{50, 51, 52}, {51, 52, 50}, {52, 50, 51}}));
  EXPECT_EQ(MvYcbViewGroups(4, 3)[2], (std::vector<int>{52, 53, 50, 51}));
  EXPECT_EQ(MvYcbViewGroups(1, 3), (std::vector<std::vector<int>>(3, std::vector<int>{50})));

  std::vector<MvYcbPose> poses;
  for (int f : groups[1]) poses.push_back(dataset.ReadFrame(7, f).pose);
  const std::vector<Rigid3d> cam0_from_cams = MvYcbCam0FromCams(poses);
  ASSERT_EQ(cam0_from_cams.size(), 3u);
  EXPECT_THAT(cam0_from_cams[0].ToMatrix4(), EigenNear(Eigen::Matrix4d::Identity(), 1e-12));
  // A world point seen from frames 52 and 51 lands at the same place in frame 51's camera frame.
  const Eigen::Vector3d world(0.3, 0.1, -0.4);
  EXPECT_THAT(cam0_from_cams[1] * (WorldFromCam(52).Inverse() * world),
              EigenNear(WorldFromCam(51).Inverse() * world, 1e-12));

  EXPECT_EQ(dataset.ReadSplit("train"), (std::vector<int>{7, 12, 13}));
  ExpectErrorWith([&] { dataset.ReadSplit("val"); }, {"val.txt", "entry 1", "no sequence number"});
  ExpectErrorWith([&] { dataset.ReadFrame(7, 60); }, {"pose0060.yaml", "does not exist"});
  ExpectErrorWith([&] { MvYcbDataset(root + "/nowhere"); }, {"nowhere", "no data/ folder"});
}

TEST(MvYcbDataset, MismatchedImageSizesNameTheFiles) {
  const std::string root = WriteDataset();
  const std::string segment = root + "/data/sequence000000007/segment/segment0052.png";
  ASSERT_TRUE(cv::imwrite(segment, cv::Mat(240, 320, CV_8UC1, cv::Scalar(0))));
  ExpectErrorWith([&] { MvYcbDataset(root).ReadFrame(7, 52); },
                  {"frame0052.jpg", segment, "320x240"});
}

TEST(MvYcb, DefaultSplitAsTheReference) {
  const std::vector<int> train = MvYcbDefaultSplit(true);
  const std::vector<int> val = MvYcbDefaultSplit(false);
  ASSERT_EQ(train.size(), 7499u);
  ASSERT_EQ(val.size(), 834u);
  EXPECT_EQ(train.back(), 7498);
  EXPECT_EQ(val.front(), 7499);
  EXPECT_EQ(val.back(), 8332);
}

}  // namespace
}  // namespace symfm6d::io
