#include "symfm6d/io/ycb_meta.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "tests/io/io_test_util.h"
#include "tests/testing/eigen_matchers.h"

namespace symfm6d::io {
namespace {

using geometry::Rigid3d;
using symfm6d::testing::EigenNear;
using testing_util::ExpectErrorWith;
using testing_util::TestDir;
using testing_util::WriteText;

std::string Join(const std::string& dir, const std::string& name) {
  return (std::filesystem::path(dir) / name).string();
}

YcbMeta ExampleMeta(int n) {
  YcbMeta meta;
  meta.factor_depth = 10000;
  for (int k = 0; k < n; ++k) {
    meta.cls_indexes.push_back(3 * k + 1);
    meta.cam_from_obj.push_back(
        Rigid3d::AxisAngle(Eigen::Vector3d(1, 2 + k, 3), 0.3 + 0.2 * k) *
        Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01 * k, -0.02, 0.8 + 0.1 * k)));
  }
  return meta;
}

// The rank, dims and MATLAB class of one variable as stored in the file.
struct StoredInfo {
  int rank = 0;
  std::vector<size_t> dims;
  matio_classes class_type = MAT_C_EMPTY;
};

StoredInfo InfoOf(const std::string& path, const char* name) {
  StoredInfo info;
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  EXPECT_NE(mat, nullptr);
  if (mat == nullptr) return info;
  matvar_t* var = Mat_VarReadInfo(mat, name);
  EXPECT_NE(var, nullptr) << name;
  if (var != nullptr) {
    info.rank = var->rank;
    info.dims.assign(var->dims, var->dims + var->rank);
    info.class_type = var->class_type;
    Mat_VarFree(var);
  }
  Mat_Close(mat);
  return info;
}

// A raw double variable for hand-made (possibly malformed) files.
struct RawVar {
  std::string name;
  std::vector<size_t> dims;
  std::vector<double> values;  // Column-major.
};

void WriteRaw(const std::string& path, const std::vector<RawVar>& vars) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  for (RawVar var : vars) {
    matvar_t* m = Mat_VarCreate(var.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE,
                                static_cast<int>(var.dims.size()), var.dims.data(),
                                var.values.data(), MAT_F_DONT_COPY_DATA);
    ASSERT_NE(m, nullptr);
    ASSERT_EQ(Mat_VarWrite(mat, m, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(m);
  }
  Mat_Close(mat);
}

// Column-major 3×4 [R | t] values.
std::vector<double> PoseValues(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Matrix<double, 3, 4> m;
  m << R, t;
  return std::vector<double>(m.data(), m.data() + 12);
}

void ExpectSamePoses(const YcbMeta& read, const YcbMeta& written) {
  ASSERT_EQ(read.cam_from_obj.size(), written.cam_from_obj.size());
  for (size_t k = 0; k < read.cam_from_obj.size(); ++k) {
    EXPECT_THAT(read.cam_from_obj[k].ToMatrix4(),
                EigenNear(written.cam_from_obj[k].ToMatrix4(), 1e-15));
  }
}

TEST(YcbMeta, RoundTripThreeObjectsWithAllFields) {
  const std::string path = Join(TestDir(), "000001-meta.mat");
  YcbMeta meta = ExampleMeta(3);
  meta.camera = geometry::YcbCameraK2();
  meta.cam_from_world = Rigid3d::AxisAngle(Eigen::Vector3d(0, 0, 1), 0.5) *
                        Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, 0.2, 0.3));
  Eigen::Matrix2Xd center(2, 3);
  center << 100.5, 200, 300, 50, 60, 70.25;
  meta.center = center;
  WriteYcbMeta(path, meta);

  const StoredInfo poses = InfoOf(path, "poses");
  EXPECT_EQ(poses.rank, 3);
  EXPECT_EQ(poses.dims, (std::vector<size_t>{3, 4, 3}));
  EXPECT_EQ(InfoOf(path, "cls_indexes").dims, (std::vector<size_t>{3, 1}));
  EXPECT_EQ(InfoOf(path, "center").dims, (std::vector<size_t>{3, 2}));

  const YcbMeta read = ReadYcbMeta(path);
  EXPECT_EQ(read.factor_depth, 10000);
  EXPECT_EQ(read.cls_indexes, (std::vector<int>{1, 4, 7}));
  ExpectSamePoses(read, meta);
  ASSERT_TRUE(read.camera.has_value());
  EXPECT_EQ(read.camera->fx, 1077.836);
  EXPECT_EQ(read.camera->cy, 279.6921);
  EXPECT_EQ(read.camera->width, 640);
  ASSERT_TRUE(read.cam_from_world.has_value());
  EXPECT_THAT(read.cam_from_world->ToMatrix4(), EigenNear(meta.cam_from_world->ToMatrix4(), 1e-15));
  ASSERT_TRUE(read.center.has_value());
  EXPECT_THAT(*read.center, EigenNear(center, 0.0));
}

TEST(YcbMeta, OneObjectIsStoredAsRankTwoAndReadBack) {
  const std::string path = Join(TestDir(), "one-meta.mat");
  const YcbMeta meta = ExampleMeta(1);
  WriteYcbMeta(path, meta);
  const StoredInfo poses = InfoOf(path, "poses");
  EXPECT_EQ(poses.rank, 2);
  EXPECT_EQ(poses.dims, (std::vector<size_t>{3, 4}));
  const YcbMeta read = ReadYcbMeta(path);
  EXPECT_EQ(read.cls_indexes, std::vector<int>{1});
  ExpectSamePoses(read, meta);
  EXPECT_FALSE(read.camera.has_value());
  EXPECT_FALSE(read.cam_from_world.has_value());
  EXPECT_FALSE(read.center.has_value());
}

TEST(YcbMeta, ClassIdsStoredAsDoubleOrUint8AndCompressed) {
  const std::string dir = TestDir();
  const YcbMeta meta = ExampleMeta(4);
  for (const MatClass mat_class : {MatClass::kDouble, MatClass::kUint8, MatClass::kInt32}) {
    for (const bool compress : {false, true}) {
      const std::string path = Join(dir, "meta_" + std::to_string(static_cast<int>(mat_class)) +
                                             (compress ? "_z" : "") + ".mat");
      YcbMetaWriteOptions options;
      options.cls_indexes_class = mat_class;
      options.factor_depth_class = MatClass::kUint16;
      options.compress = compress;
      WriteYcbMeta(path, meta, options);
      const StoredInfo cls = InfoOf(path, "cls_indexes");
      EXPECT_EQ(cls.class_type, mat_class == MatClass::kDouble  ? MAT_C_DOUBLE
                                : mat_class == MatClass::kUint8 ? MAT_C_UINT8
                                                                : MAT_C_INT32);
      EXPECT_EQ(InfoOf(path, "factor_depth").class_type, MAT_C_UINT16);
      const YcbMeta read = ReadYcbMeta(path);
      EXPECT_EQ(read.cls_indexes, (std::vector<int>{1, 4, 7, 10})) << path;
      EXPECT_EQ(read.factor_depth, 10000) << path;
      ExpectSamePoses(read, meta);
    }
  }
}

TEST(YcbMeta, MissingFieldsNameTheFileAndField) {
  const std::string dir = TestDir();
  const std::vector<double> pose =
      PoseValues(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1));
  const std::string no_poses = Join(dir, "no_poses.mat");
  WriteRaw(no_poses, {{"factor_depth", {1, 1}, {10000}}, {"cls_indexes", {1, 1}, {2}}});
  ExpectErrorWith([&] { ReadYcbMeta(no_poses); }, {no_poses, "'poses'", "missing"});

  const std::string no_factor = Join(dir, "no_factor.mat");
  WriteRaw(no_factor, {{"cls_indexes", {1, 1}, {2}}, {"poses", {3, 4}, pose}});
  ExpectErrorWith([&] { ReadYcbMeta(no_factor); }, {no_factor, "'factor_depth'", "missing"});

  const std::string no_cls = Join(dir, "no_cls.mat");
  WriteRaw(no_cls, {{"factor_depth", {1, 1}, {10000}}, {"poses", {3, 4}, pose}});
  ExpectErrorWith([&] { ReadYcbMeta(no_cls); }, {no_cls, "'cls_indexes'", "missing"});

  const std::string missing = Join(dir, "absent.mat");
  ExpectErrorWith([&] { ReadYcbMeta(missing); }, {missing, "does not exist"});

  const std::string garbage = Join(dir, "garbage.mat");
  WriteText(garbage, "MATLAB? no, just text that is long enough to be mistaken for a header");
  ExpectErrorWith([&] { ReadYcbMeta(garbage); }, {garbage});
}

TEST(YcbMeta, WrongShapesAndValuesNameTheFileAndField) {
  const std::string dir = TestDir();
  const std::vector<double> pose =
      PoseValues(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1));
  const RawVar factor{"factor_depth", {1, 1}, {10000}};
  const RawVar cls1{"cls_indexes", {1, 1}, {2}};
  const RawVar poses1{"poses", {3, 4}, pose};

  const std::string square = Join(dir, "square.mat");
  WriteRaw(square, {factor, cls1, {"poses", {3, 3}, std::vector<double>(9, 0.0)}});
  ExpectErrorWith([&] { ReadYcbMeta(square); }, {square, "'poses'", "3x3", "3x4xN"});

  const std::string count = Join(dir, "count.mat");
  std::vector<double> two_poses = pose;
  two_poses.insert(two_poses.end(), pose.begin(), pose.end());
  WriteRaw(count, {factor, cls1, {"poses", {3, 4, 2}, two_poses}});
  ExpectErrorWith([&] { ReadYcbMeta(count); }, {count, "'cls_indexes'", "1x1", "2x1"});

  const std::string zero_id = Join(dir, "zero_id.mat");
  WriteRaw(zero_id, {factor, {"cls_indexes", {1, 1}, {0}}, poses1});
  ExpectErrorWith([&] { ReadYcbMeta(zero_id); }, {zero_id, "'cls_indexes'", "positive integer"});

  const std::string fraction = Join(dir, "fraction.mat");
  WriteRaw(fraction, {factor, {"cls_indexes", {1, 1}, {2.5}}, poses1});
  ExpectErrorWith([&] { ReadYcbMeta(fraction); }, {fraction, "'cls_indexes'", "2.5"});

  Eigen::Matrix3d skewed = Eigen::Matrix3d::Identity();
  skewed(0, 1) = 0.2;
  const std::string not_rotation = Join(dir, "not_rotation.mat");
  WriteRaw(not_rotation,
           {factor, cls1, {"poses", {3, 4}, PoseValues(skewed, Eigen::Vector3d(0, 0, 1))}});
  ExpectErrorWith([&] { ReadYcbMeta(not_rotation); }, {not_rotation, "'poses'", "object 0"});

  const std::string factor_shape = Join(dir, "factor_shape.mat");
  WriteRaw(factor_shape, {{"factor_depth", {1, 2}, {1, 2}}, cls1, poses1});
  ExpectErrorWith([&] { ReadYcbMeta(factor_shape); }, {factor_shape, "'factor_depth'", "1x2"});

  const std::string factor_zero = Join(dir, "factor_zero.mat");
  WriteRaw(factor_zero, {{"factor_depth", {1, 1}, {0}}, cls1, poses1});
  ExpectErrorWith([&] { ReadYcbMeta(factor_zero); }, {factor_zero, "'factor_depth'", "positive"});

  const std::string k_shape = Join(dir, "k_shape.mat");
  WriteRaw(k_shape,
           {factor, cls1, poses1, {"intrinsic_matrix", {3, 2}, std::vector<double>(6, 1)}});
  ExpectErrorWith([&] { ReadYcbMeta(k_shape); }, {k_shape, "'intrinsic_matrix'", "3x2"});

  const std::string rt_shape = Join(dir, "rt_shape.mat");
  WriteRaw(
      rt_shape,
      {factor, cls1, poses1, {"rotation_translation_matrix", {4, 4}, std::vector<double>(16)}});
  ExpectErrorWith([&] { ReadYcbMeta(rt_shape); },
                  {rt_shape, "'rotation_translation_matrix'", "4x4", "3x4"});

  const std::string center_shape = Join(dir, "center_shape.mat");
  WriteRaw(center_shape, {factor, cls1, poses1, {"center", {1, 3}, {1, 2, 3}}});
  ExpectErrorWith([&] { ReadYcbMeta(center_shape); }, {center_shape, "'center'", "1x3"});

  const std::string nan = Join(dir, "nan.mat");
  std::vector<double> nan_pose = pose;
  nan_pose[10] = std::nan("");
  WriteRaw(nan, {factor, cls1, {"poses", {3, 4}, nan_pose}});
  ExpectErrorWith([&] { ReadYcbMeta(nan); }, {nan, "'poses'", "NaN"});
}

TEST(YcbMeta, TruncatedFilesNameTheFile) {
  const std::string dir = TestDir();
  YcbMeta meta = ExampleMeta(3);
  meta.camera = geometry::YcbCameraK1();  // The last field: optional, so a cut must not hide it.
  for (const bool compress : {false, true}) {
    const std::string full = Join(dir, compress ? "full_z.mat" : "full.mat");
    YcbMetaWriteOptions options;
    options.compress = compress;
    WriteYcbMeta(full, meta, options);
    const size_t size = std::filesystem::file_size(full);
    for (const size_t cut : {size - 1, size - 8, size / 2, size_t{130}, size_t{100}}) {
      const std::string path =
          Join(dir, "cut_" + std::to_string(cut) + (compress ? "_z" : "") + ".mat");
      std::filesystem::copy_file(full, path);
      std::filesystem::resize_file(path, cut);
      ExpectErrorWith([&] { ReadYcbMeta(path); }, {path});
      try {
        ReadYcbMeta(path);
      } catch (const core::Error& error) {
        const std::string message = error.what();
        EXPECT_TRUE(message.find("truncated") != std::string::npos ||
                    message.find("cannot be opened") != std::string::npos)
            << message;
      }
    }
  }
}

// Inputs found by fuzz/fuzz_ycb_meta: matio allocated what a corrupt size declared (GiBs) before
// reading, from a MAT v4 header (any file without the 128-byte v5 header) and from the
// dimensions tag of an array.
TEST(YcbMeta, CorruptSizesAreErrorsNotAllocations) {
  const std::string dir = TestDir();
  const std::string v4 = Join(dir, "v4.mat");
  WriteText(v4, std::string("\0\0\0\0\xcd\x34\x2d\x70", 8) + "c-TT-file, Pat-ile,");
  ExpectErrorWith([&] { ReadYcbMeta(v4); }, {v4, "cannot be opened", "128-byte"});
  const std::string no_v5 = Join(dir, "no_v5.mat");
  WriteText(no_v5, std::string(200, 'x'));
  ExpectErrorWith([&] { ReadYcbMeta(no_v5); }, {no_v5, "cannot be opened", "MAT v5"});

  const std::string good = Join(dir, "good.mat");
  WriteYcbMeta(good, ExampleMeta(2));
  std::ifstream stream(good, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
  // First element: tag (8 bytes), array flags (8 + 8), then the dimensions tag: its size.
  ASSERT_EQ(bytes[128], 14);
  bytes[128 + 8 + 16 + 4 + 3] = 0x5f;
  const std::string dims = Join(dir, "dims.mat");
  WriteText(dims, bytes);
  ExpectErrorWith([&] { ReadYcbMeta(dims); }, {dims, "corrupt MAT file", "declares"});
}

TEST(YcbMeta, NonNumericFieldIsAnError) {
  const std::string path = Join(TestDir(), "char.mat");
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  char text[] = "abc";
  size_t dims[2] = {1, 3};
  matvar_t* var =
      Mat_VarCreate("factor_depth", MAT_C_CHAR, MAT_T_UINT8, 2, dims, text, MAT_F_DONT_COPY_DATA);
  ASSERT_NE(var, nullptr);
  ASSERT_EQ(Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(var);
  Mat_Close(mat);
  ExpectErrorWith([&] { ReadYcbMeta(path); }, {path, "'factor_depth'", "not a numeric array"});
}

TEST(YcbMeta, WriterChecksObjectCounts) {
  YcbMeta meta = ExampleMeta(2);
  meta.cls_indexes.push_back(5);
  ExpectErrorWith([&] { WriteYcbMeta(Join(TestDir(), "bad.mat"), meta); },
                  {"bad.mat", "3 class ids"});
}

}  // namespace
}  // namespace symfm6d::io
