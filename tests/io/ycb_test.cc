#include "symfm6d/io/ycb.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>

#include "tests/io/io_test_util.h"
#include "tests/testing/eigen_matchers.h"

namespace symfm6d::io {
namespace {

using geometry::Rigid3d;
using symfm6d::testing::EigenNear;
using testing_util::ExpectErrorWith;
using testing_util::TestDir;
using testing_util::WriteText;

// Writes one frame of `item` under `root`: 640×480 images, depth raw 7500, two objects.
void WriteFrame(const std::string& root,
                const std::string& item,
                bool with_intrinsics,
                cv::Size depth_size = cv::Size(640, 480)) {
  const std::string prefix = YcbItemPrefix(root, item);
  std::filesystem::create_directories(std::filesystem::path(prefix).parent_path());
  cv::Mat bgr(480, 640, CV_8UC3, cv::Scalar(5, 6, 7));
  ASSERT_TRUE(cv::imwrite(prefix + "-color.png", bgr));
  cv::Mat depth(depth_size, CV_16UC1, cv::Scalar(7500));
  depth.at<uint16_t>(0, 0) = 0;
  ASSERT_TRUE(cv::imwrite(prefix + "-depth.png", depth));
  cv::Mat label(480, 640, CV_8UC1, cv::Scalar(0));
  label(cv::Rect(10, 20, 30, 40)).setTo(12);
  ASSERT_TRUE(cv::imwrite(prefix + "-label.png", label));
  YcbMeta meta;
  meta.factor_depth = 10000;
  meta.cls_indexes = {12, 3};
  meta.cam_from_obj = {Rigid3d::AxisAngle(Eigen::Vector3d(0, 1, 0), 0.4),
                       Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, 0, 0.9))};
  if (with_intrinsics) {
    geometry::PinholeCamera camera{1000, 1001, 320, 240, 640, 480};
    meta.camera = camera;
  }
  WriteYcbMeta(prefix + "-meta.mat", meta);
}

TEST(ReadYcbFrame, RealFrameWithAllImages) {
  const std::string root = TestDir();
  WriteFrame(root, "data/0048/000001", /*with_intrinsics=*/false);
  const YcbFrame frame = ReadYcbFrame(root, "data/0048/000001");
  EXPECT_EQ(frame.item, "data/0048/000001");
  EXPECT_EQ(frame.color.type(), CV_8UC3);
  EXPECT_EQ(frame.color.at<cv::Vec3b>(5, 5), cv::Vec3b(7, 6, 5));
  ASSERT_EQ(frame.depth.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(frame.depth.at<float>(100, 100), 0.75f);  // TV12: 7500 / 10000.
  EXPECT_EQ(frame.depth.at<float>(0, 0), 0.f);
  EXPECT_EQ(frame.label.at<uint8_t>(25, 15), 12);
  EXPECT_EQ(frame.label.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(frame.meta.cls_indexes, (std::vector<int>{12, 3}));
  EXPECT_NEAR(frame.meta.cam_from_obj[1].translation().z(), 0.9, 1e-15);
  // No intrinsic_matrix: K1 by video number (48 < 60).
  EXPECT_EQ(frame.camera.fx, geometry::YcbCameraK1().fx);
  EXPECT_EQ(frame.camera.width, 640);
  EXPECT_EQ(frame.camera.height, 480);
}

TEST(ReadYcbFrame, CameraFromMetaOrByVideoNumber) {
  const std::string root = TestDir();
  WriteFrame(root, "data/0072/000010", /*with_intrinsics=*/true);
  WriteFrame(root, "data/0073/000010", /*with_intrinsics=*/false);
  EXPECT_EQ(ReadYcbFrame(root, "data/0072/000010").camera.fx, 1000);
  YcbReadOptions by_video;
  by_video.camera_source = YcbCameraSource::kByVideoNumber;
  EXPECT_EQ(ReadYcbFrame(root, "data/0072/000010", by_video).camera.fx, geometry::YcbCameraK2().fx);
  EXPECT_EQ(ReadYcbFrame(root, "data/0073/000010").camera.cy, geometry::YcbCameraK2().cy);
}

TEST(ReadYcbFrame, SyntheticFrame) {
  const std::string root = TestDir();
  WriteFrame(root, "data_syn/000123", /*with_intrinsics=*/false);
  const YcbFrame frame = ReadYcbFrame(root, "data_syn/000123");
  EXPECT_EQ(frame.camera.cx, geometry::YcbCameraK1().cx);
  EXPECT_EQ(frame.meta.num_objects(), 2);
}

TEST(ReadYcbFrame, BadFramesNameTheFile) {
  const std::string root = TestDir();
  WriteFrame(root, "data/0001/000001", false, cv::Size(320, 240));
  ExpectErrorWith([&] { ReadYcbFrame(root, "data/0001/000001"); },
                  {"000001-color.png", "000001-depth.png", "320x240", "differ in size"});

  WriteFrame(root, "data/0002/000001", false);
  const std::string label = YcbItemPrefix(root, "data/0002/000001") + "-label.png";
  std::filesystem::remove(label);
  ExpectErrorWith([&] { ReadYcbFrame(root, "data/0002/000001"); }, {label, "does not exist"});

  const std::string meta = YcbItemPrefix(root, "data/0003/000001") + "-meta.mat";
  ExpectErrorWith([&] { ReadYcbFrame(root, "data/0003/000001"); }, {meta, "does not exist"});

  ExpectErrorWith([&] { ReadYcbFrame(root, "data/48/1"); }, {"data/48/1", "neither"});

  // Unknown class ids: the frame holds ids 12 and 3 (meta) and 12 (label).
  WriteFrame(root, "data/0004/000001", false);
  YcbReadOptions options;
  options.num_classes = 21;
  EXPECT_NO_THROW(ReadYcbFrame(root, "data/0004/000001", options));
  options.num_classes = 11;
  ExpectErrorWith([&] { ReadYcbFrame(root, "data/0004/000001", options); },
                  {"000001-meta.mat", "cls_indexes entry 0 is 12", "unknown class"});
  const std::string label4 = YcbItemPrefix(root, "data/0004/000001") + "-label.png";
  ASSERT_TRUE(cv::imwrite(label4, cv::Mat(480, 640, CV_8UC1, cv::Scalar(22))));
  options.num_classes = 21;
  ExpectErrorWith([&] { ReadYcbFrame(root, "data/0004/000001", options); },
                  {label4, "class id 22", "unknown class"});
}

TEST(YcbCam0FromCams, FromRotationTranslationMatrix) {
  const std::string root = TestDir();
  std::vector<YcbFrame> views;
  std::vector<Rigid3d> cam_from_worlds;
  for (int i = 0; i < 3; ++i) {
    const std::string item = "data/0050/00000" + std::to_string(i + 1);
    WriteFrame(root, item, false);
    YcbMeta meta = ReadYcbMeta(YcbItemPrefix(root, item) + "-meta.mat");
    cam_from_worlds.push_back(Rigid3d::AxisAngle(Eigen::Vector3d(1, 1, i), 0.2 * i) *
                              Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0.1 * i, 1)));
    meta.cam_from_world = cam_from_worlds.back();
    WriteYcbMeta(YcbItemPrefix(root, item) + "-meta.mat", meta);
    views.push_back(ReadYcbFrame(root, item));
  }
  const std::vector<Rigid3d> cam0_from_cams = YcbCam0FromCams(views);
  ASSERT_EQ(cam0_from_cams.size(), 3u);
  const Eigen::Vector3d world(0.2, -0.1, 0.5);
  for (int v = 0; v < 3; ++v) {
    EXPECT_THAT(cam0_from_cams[v] * (cam_from_worlds[v] * world),
                EigenNear(cam_from_worlds[0] * world, 1e-12));
  }
  WriteFrame(root, "data/0050/000009", false);
  views.push_back(ReadYcbFrame(root, "data/0050/000009"));
  ExpectErrorWith([&] { YcbCam0FromCams(views); },
                  {"data/0050/000009", "rotation_translation_matrix"});
}

TEST(YcbLists, ItemsKeyframesAndClasses) {
  const std::string dir = TestDir();
  const std::string list = dir + "/train_data_list.txt";
  WriteText(list, "data/0000/000001\ndata/0091/001234\r\n\ndata_syn/079999\n");
  EXPECT_EQ(ReadYcbItemList(list),
            (std::vector<std::string>{"data/0000/000001", "data/0091/001234", "data_syn/079999"}));
  const std::string bad = dir + "/bad_list.txt";
  WriteText(bad, "data/0000/000001\ndata/00a0/000001\n");
  ExpectErrorWith([&] { ReadYcbItemList(bad); }, {bad, "entry 2", "data/00a0/000001"});

  const std::string keyframes = dir + "/keyframe.txt";
  WriteText(keyframes, "0048/000001\n0059/002949\n");
  EXPECT_EQ(ReadYcbKeyframes(keyframes),
            (std::vector<std::string>{"data/0048/000001", "data/0059/002949"}));
  const std::string bad_keyframes = dir + "/bad_keyframe.txt";
  WriteText(bad_keyframes, "0048/000001\ndata/0048/000002\n");
  ExpectErrorWith([&] { ReadYcbKeyframes(bad_keyframes); }, {bad_keyframes, "entry 2"});

  const std::string classes = dir + "/classes.txt";
  WriteText(classes, "002_master_chef_can\n003_cracker_box\n");
  const std::vector<std::string> names = ReadYcbClasses(classes);
  ASSERT_EQ(names.size(), 2u);
  EXPECT_EQ(names[1], "003_cracker_box");  // class id 2.
  ExpectErrorWith([&] { ReadYcbClasses(dir + "/none.txt"); }, {"none.txt", "does not exist"});
}

TEST(YcbObjects, PointsKeypointsAndCorners) {
  const std::string dir = TestDir();
  const std::string points = dir + "/models/002_master_chef_can/points.xyz";
  WriteText(points, "0.1 0.2 0.3\n-0.01 0.02 -0.03\n1e-3 0 5\n");
  const Eigen::Matrix3Xd xyz = ReadXyzPoints(points);
  ASSERT_EQ(xyz.cols(), 3);
  EXPECT_EQ(xyz(1, 0), 0.2);
  EXPECT_EQ(xyz(2, 1), -0.03);
  EXPECT_EQ(xyz(0, 2), 1e-3);

  const std::string bad_points = dir + "/bad.xyz";
  WriteText(bad_points, "0.1 0.2 0.3\n0.1 0.2\n");
  ExpectErrorWith([&] { ReadXyzPoints(bad_points); }, {bad_points, "line 2", "expected 3"});
  const std::string nan_points = dir + "/nan.xyz";
  WriteText(nan_points, "0.1 abc 0.3\n");
  ExpectErrorWith([&] { ReadXyzPoints(nan_points); }, {nan_points, "line 1", "'abc'"});

  std::string kps_text;
  for (int i = 0; i < 8; ++i) kps_text += std::to_string(i) + " 0 " + std::to_string(-i) + "\n";
  const std::string kps = dir + "/002_master_chef_can_8_kps.txt";
  WriteText(kps, kps_text);
  const Eigen::Matrix3Xd keypoints = ReadKeypoints(kps, 8);
  ASSERT_EQ(keypoints.cols(), 8);
  EXPECT_EQ(keypoints(0, 7), 7);
  EXPECT_EQ(keypoints(2, 7), -7);
  ExpectErrorWith([&] { ReadKeypoints(kps, 9); }, {kps, "expected 9 rows"});

  const std::string corners = dir + "/002_master_chef_can_corners.txt";
  std::string corner_text;
  for (int i = 0; i < 8; ++i) {
    corner_text += std::string(i & 1 ? "0.1" : "-0.05") + " " + (i & 2 ? "0.2" : "0.0") + " " +
                   (i & 4 ? "0.3" : "-0.1") + "\n";
  }
  WriteText(corners, corner_text);
  EXPECT_THAT(ReadCenterFromCorners(corners), EigenNear(Eigen::Vector3d(0.025, 0.1, 0.1), 1e-15));
  WriteText(dir + "/short_corners.txt", "0 0 0\n");
  ExpectErrorWith([&] { ReadCenterFromCorners(dir + "/short_corners.txt"); },
                  {"short_corners.txt", "expected 8 rows"});
}

}  // namespace
}  // namespace symfm6d::io
