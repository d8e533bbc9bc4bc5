#include "symfm6d/io/image_io.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <vector>

#include "tests/io/io_test_util.h"

namespace symfm6d::io {
namespace {

using testing_util::ExpectErrorWith;
using testing_util::TestDir;
using testing_util::Truncate;
using testing_util::WriteText;

std::string Join(const std::string& dir, const std::string& name) {
  return (std::filesystem::path(dir) / name).string();
}

TEST(ReadColor, PngIsRgbOrder) {
  const std::string path = Join(TestDir(), "color.png");
  cv::Mat bgr(4, 5, CV_8UC3, cv::Scalar(10, 20, 30));  // OpenCV writes B, G, R.
  ASSERT_TRUE(cv::imwrite(path, bgr));
  const cv::Mat rgb = ReadColor(path);
  EXPECT_EQ(rgb.type(), CV_8UC3);
  EXPECT_EQ(rgb.cols, 5);
  EXPECT_EQ(rgb.rows, 4);
  EXPECT_EQ(rgb.at<cv::Vec3b>(2, 3), cv::Vec3b(30, 20, 10));
}

TEST(ReadColor, AlphaIsDroppedAndGreyExpanded) {
  const std::string dir = TestDir();
  cv::Mat bgra(3, 3, CV_8UC4, cv::Scalar(1, 2, 3, 128));
  ASSERT_TRUE(cv::imwrite(Join(dir, "alpha.png"), bgra));
  const cv::Mat rgb = ReadColor(Join(dir, "alpha.png"));
  EXPECT_EQ(rgb.type(), CV_8UC3);
  EXPECT_EQ(rgb.at<cv::Vec3b>(1, 1), cv::Vec3b(3, 2, 1));

  cv::Mat grey(3, 3, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(cv::imwrite(Join(dir, "grey.png"), grey));
  EXPECT_EQ(ReadColor(Join(dir, "grey.png")).at<cv::Vec3b>(0, 2), cv::Vec3b(77, 77, 77));
}

TEST(ReadColor, Jpeg) {
  const std::string path = Join(TestDir(), "color.jpg");
  cv::Mat bgr(16, 16, CV_8UC3, cv::Scalar(40, 120, 200));
  ASSERT_TRUE(cv::imwrite(path, bgr));
  const cv::Mat rgb = ReadColor(path);
  ASSERT_EQ(rgb.type(), CV_8UC3);
  const cv::Vec3b pixel = rgb.at<cv::Vec3b>(8, 8);
  EXPECT_NEAR(pixel[0], 200, 3);
  EXPECT_NEAR(pixel[2], 40, 3);
}

TEST(ReadColor, BadFilesNameTheFileAndTheProblem) {
  const std::string dir = TestDir();
  const std::string missing = Join(dir, "missing.png");
  ExpectErrorWith([&] { ReadColor(missing); }, {missing, "does not exist"});

  const std::string empty = Join(dir, "empty.png");
  WriteText(empty, "");
  ExpectErrorWith([&] { ReadColor(empty); }, {empty, "empty"});

  const std::string garbage = Join(dir, "garbage.png");
  WriteText(garbage, "this is not an image at all");
  ExpectErrorWith([&] { ReadColor(garbage); }, {garbage, "cannot be decoded"});

  cv::Mat noise(64, 64, CV_8UC3);
  cv::randu(noise, 0, 255);
  const std::string png = Join(dir, "truncated.png");
  ASSERT_TRUE(cv::imwrite(png, noise));
  Truncate(png, std::filesystem::file_size(png) / 2);
  ExpectErrorWith([&] { ReadColor(png); }, {png, "truncated PNG"});

  const std::string jpg = Join(dir, "truncated.jpg");
  ASSERT_TRUE(cv::imwrite(jpg, noise));
  Truncate(jpg, std::filesystem::file_size(jpg) / 2);
  ExpectErrorWith([&] { ReadColor(jpg); }, {jpg, "truncated JPEG"});

  const std::string deep = Join(dir, "deep.png");
  ASSERT_TRUE(cv::imwrite(deep, cv::Mat(4, 4, CV_16UC3, cv::Scalar(1000, 2000, 3000))));
  ExpectErrorWith([&] { ReadColor(deep); }, {deep, "8 bits", "16-bit"});

  // A small file whose header declares a huge image is rejected before OpenCV allocates it.
  std::vector<unsigned char> bytes;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)), bytes));
  for (int i : {18, 22}) bytes[i] = 0x7F;  // IHDR width and height: 0x7F00 = 32512.
  const std::string huge = Join(dir, "huge.png");
  WriteText(huge, std::string(bytes.begin(), bytes.end()));
  ExpectErrorWith([&] { ReadColor(huge); }, {huge, "header declares", "pixels"});
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)), bytes));
  for (size_t i = 2; i + 8 < bytes.size(); ++i) {
    if (bytes[i] == 0xFF && bytes[i + 1] == 0xC0) bytes[i + 5] = bytes[i + 7] = 0x7F;  // SOF0.
  }
  const std::string huge_jpg = Join(dir, "huge.jpg");
  WriteText(huge_jpg, std::string(bytes.begin(), bytes.end()));
  ExpectErrorWith([&] { ReadColor(huge_jpg); }, {huge_jpg, "header declares", "pixels"});
}

// formats_metrics.md TV12: YCB raw 7500 / 10000 = 0.75 m; BOP ycbv 7500 × 0.1 mm = 750 mm.
TEST(ReadDepthPng, WorkedExamples) {
  const std::string path = Join(TestDir(), "depth.png");
  cv::Mat raw(2, 3, CV_16UC1, cv::Scalar(7500));
  raw.at<uint16_t>(1, 2) = 0;
  ASSERT_TRUE(cv::imwrite(path, raw));
  const cv::Mat ycb = ReadDepthPng(path, 1.0 / 10000.0);
  ASSERT_EQ(ycb.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(ycb.at<float>(0, 0), 0.75f);
  EXPECT_EQ(ycb.at<float>(1, 2), 0.f);
  const cv::Mat bop = ReadDepthPng(path, 0.1 / 1000.0);
  EXPECT_FLOAT_EQ(bop.at<float>(0, 1) * 1000.f, 750.f);
}

TEST(ReadDepthPng, WrongBitDepthChannelsCorruptMissingAndScale) {
  const std::string dir = TestDir();
  const std::string eight = Join(dir, "eight.png");
  ASSERT_TRUE(cv::imwrite(eight, cv::Mat(3, 3, CV_8UC1, cv::Scalar(7))));
  ExpectErrorWith([&] { ReadDepthPng(eight, 1e-4); }, {eight, "16-bit", "8-bit"});

  const std::string three = Join(dir, "three.png");
  ASSERT_TRUE(cv::imwrite(three, cv::Mat(3, 3, CV_16UC3, cv::Scalar(7, 7, 7))));
  ExpectErrorWith([&] { ReadDepthPng(three, 1e-4); }, {three, "one channel", "3"});

  cv::Mat noise(64, 64, CV_16UC1);
  cv::randu(noise, 0, 65535);
  const std::string truncated = Join(dir, "truncated.png");
  ASSERT_TRUE(cv::imwrite(truncated, noise));
  Truncate(truncated, 100);
  ExpectErrorWith([&] { ReadDepthPng(truncated, 1e-4); }, {truncated, "truncated"});

  const std::string missing = Join(dir, "nope.png");
  ExpectErrorWith([&] { ReadDepthPng(missing, 1e-4); }, {missing, "does not exist"});

  const std::string good = Join(dir, "good.png");
  ASSERT_TRUE(cv::imwrite(good, cv::Mat(3, 3, CV_16UC1, cv::Scalar(7))));
  ExpectErrorWith([&] { ReadDepthPng(good, 0.0); }, {good, "scale"});
}

TEST(ReadLabelPng, KeepsEightAndSixteenBitIds) {
  const std::string dir = TestDir();
  cv::Mat ids8(2, 2, CV_8UC1, cv::Scalar(0));
  ids8.at<uint8_t>(1, 0) = 21;
  ASSERT_TRUE(cv::imwrite(Join(dir, "l8.png"), ids8));
  const cv::Mat label8 = ReadLabelPng(Join(dir, "l8.png"));
  EXPECT_EQ(label8.type(), CV_8UC1);
  EXPECT_EQ(label8.at<uint8_t>(1, 0), 21);

  cv::Mat ids16(2, 2, CV_16UC1, cv::Scalar(0));
  ids16.at<uint16_t>(0, 1) = 300;
  ASSERT_TRUE(cv::imwrite(Join(dir, "l16.png"), ids16));
  const cv::Mat label16 = ReadLabelPng(Join(dir, "l16.png"));
  EXPECT_EQ(label16.type(), CV_16UC1);
  EXPECT_EQ(label16.at<uint16_t>(0, 1), 300);

  const std::string rgb = Join(dir, "rgb.png");
  ASSERT_TRUE(cv::imwrite(rgb, cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3))));
  ExpectErrorWith([&] { ReadLabelPng(rgb); }, {rgb, "one channel"});
}

TEST(ReadMaskPng, NonZeroBecomes255) {
  const std::string path = Join(TestDir(), "mask.png");
  cv::Mat mask(2, 2, CV_8UC1, cv::Scalar(0));
  mask.at<uint8_t>(0, 0) = 1;
  ASSERT_TRUE(cv::imwrite(path, mask));
  const cv::Mat read = ReadMaskPng(path);
  EXPECT_EQ(read.type(), CV_8UC1);
  EXPECT_EQ(read.at<uint8_t>(0, 0), 255);
  EXPECT_EQ(read.at<uint8_t>(1, 1), 0);
}

TEST(WriteImageAtomic, CreatesFoldersAndLeavesNothingHalfWritten) {
  const std::string dir = TestDir();
  const std::string path = Join(dir, "a/b/sheet.png");
  cv::Mat bgr(3, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  WriteImageAtomic(path, bgr);
  const cv::Mat rgb = ReadColor(path);
  ASSERT_EQ(rgb.size(), bgr.size());
  EXPECT_EQ(rgb.at<cv::Vec3b>(1, 2), cv::Vec3b(3, 2, 1));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  ExpectErrorWith([&] { WriteImageAtomic(Join(dir, "empty.png"), cv::Mat()); },
                  {"empty.png", "empty image"});
  ExpectErrorWith([&] { WriteImageAtomic(Join(dir, "sheet.nope"), bgr); },
                  {"sheet.nope", "cannot encode"});
  WriteText(Join(dir, "file"), "x");  // A file where a folder would go.
  ExpectErrorWith([&] { WriteImageAtomic(Join(dir, "file/x.png"), bgr); },
                  {"x.png", "cannot create the folder"});
  EXPECT_FALSE(std::filesystem::exists(Join(dir, "empty.png")));
  EXPECT_FALSE(std::filesystem::exists(Join(dir, "sheet.nope")));
}

TEST(CheckSameSize, NamesBothFiles) {
  const cv::Mat a(480, 640, CV_8UC3), b(480, 640, CV_32F), c(240, 320, CV_8U);
  EXPECT_NO_THROW(CheckSameSize({{"a.png", &a}, {"b.png", &b}}, 640, 480));
  ExpectErrorWith(
      [&] {
        CheckSameSize({{"a.png", &a}, {"c.png", &c}});
      },
      {"a.png", "640x480", "c.png", "320x240"});
  ExpectErrorWith(
      [&] {
        CheckSameSize({{"c.png", &c}}, 640, 480);
      },
      {"c.png", "camera is 640x480"});
}

}  // namespace
}  // namespace symfm6d::io
