#include "symfm6d/io/ycb_meta.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "tests/io/io_test_util.h"
#include "tests/testing/eigen_matchers.h"
#include <zlib.h>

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

std::string ReadBytes(const std::string& path) {
  std::ifstream stream(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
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

  // The array flags part declaring 48 bytes instead of 8 (found by fuzz_ycb_meta: matio reads
  // the dimensions tag 16 bytes in, here out of the flags' data: a 3 GiB allocation).
  bytes = ReadBytes(good);
  ASSERT_EQ(bytes[128 + 8], 6);
  bytes[128 + 8 + 4] = 48;
  const std::string flags = Join(dir, "flags.mat");
  WriteText(flags, bytes);
  ExpectErrorWith([&] { ReadYcbMeta(flags); }, {flags, "corrupt MAT file", "array flags"});
}

// Hand-made MAT v5 elements (little-endian) for malformed compressed files.
void PutU32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PadTo8(std::string* out) {
  while (out->size() % 8 != 0) out->push_back('\0');
}
// A miMATRIX element: flags (class), dimensions, name, then `rest` (data sub-elements).
std::string MatrixElement(uint32_t mat_class,
                          const std::vector<uint32_t>& dims,
                          const std::string& name,
                          const std::string& rest) {
  std::string body;
  PutU32(&body, 6), PutU32(&body, 8), PutU32(&body, mat_class), PutU32(&body, 0);
  PutU32(&body, 5), PutU32(&body, static_cast<uint32_t>(4 * dims.size()));
  for (uint32_t d : dims) PutU32(&body, d);
  PadTo8(&body);
  PutU32(&body, 1), PutU32(&body, static_cast<uint32_t>(name.size()));
  body += name;
  PadTo8(&body);
  body += rest;
  std::string element;
  PutU32(&element, 14), PutU32(&element, static_cast<uint32_t>(body.size()));
  return element + body;
}
// A miCOMPRESSED element holding `deflated` (a zlib stream, or anything for corrupt cases).
std::string CompressedElement(const std::string& deflated) {
  std::string element;
  PutU32(&element, 15), PutU32(&element, static_cast<uint32_t>(deflated.size()));
  return element + deflated;
}
// A zlib stream of `bytes` (Z_RLE: fast, and ~1000:1 on runs of zeros).
std::string Deflate(const std::string& bytes) {
  z_stream stream{};
  EXPECT_EQ(deflateInit2(&stream, 9, Z_DEFLATED, 15, 9, Z_RLE), Z_OK);
  std::string out(deflateBound(&stream, bytes.size()), '\0');
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  stream.avail_in = static_cast<uInt>(bytes.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&stream, Z_FINISH), Z_STREAM_END);
  out.resize(stream.total_out);
  deflateEnd(&stream);
  return out;
}

TEST(YcbMeta, CompressedFileWithAllFieldsReadsBack) {
  const std::string path = Join(TestDir(), "all_z.mat");
  YcbMeta meta = ExampleMeta(3);
  meta.camera = geometry::YcbCameraK1();
  meta.cam_from_world = Rigid3d::AxisAngle(Eigen::Vector3d(0, 1, 0), 0.5);
  meta.center = Eigen::Matrix2Xd::Constant(2, 3, 320.5);
  YcbMetaWriteOptions options;
  options.compress = true;
  WriteYcbMeta(path, meta, options);
  const std::string bytes = ReadBytes(path);
  ASSERT_GT(bytes.size(), 136u);
  EXPECT_EQ(bytes[128], 15);  // The first element is compressed (miCOMPRESSED).
  const YcbMeta read = ReadYcbMeta(path);
  ExpectSamePoses(read, meta);
  ASSERT_TRUE(read.camera && read.cam_from_world && read.center);
  EXPECT_THAT(read.camera->K(), EigenNear(meta.camera->K(), 1e-12));
  EXPECT_THAT(read.cam_from_world->ToMatrix4(), EigenNear(meta.cam_from_world->ToMatrix4(), 1e-12));
  EXPECT_THAT(*read.center, EigenNear(*meta.center, 1e-12));
}

// Compressed (zlib) variables are inflated and checked before matio reads them: matio allocates
// what the inflated tags declare, so a few hundred bytes could claim GiBs.
TEST(YcbMeta, CompressedElementsAreCheckedBeforeMatioReadsThem) {
  const std::string dir = TestDir();
  const std::string good = Join(dir, "good_z.mat");
  YcbMetaWriteOptions options;
  options.compress = true;
  WriteYcbMeta(good, ExampleMeta(2), options);
  const std::string header = ReadBytes(good).substr(0, 128);
  auto write = [&](const std::string& name, const std::string& elements) {
    const std::string path = Join(dir, name);
    WriteText(path, header + elements);
    return path;
  };

  // A cell array 'poses' of 2^20 × 2^20 elements (matio: 8 TiB of pointers) in 100 bytes.
  const std::string huge_cell =
      write("huge_cell.mat",
            CompressedElement(Deflate(MatrixElement(1, {1u << 20, 1u << 20}, "poses", ""))));
  ASSERT_LT(std::filesystem::file_size(huge_cell), 300u);
  ExpectErrorWith([&] { ReadYcbMeta(huge_cell); },
                  {huge_cell, "corrupt MAT file", "element 0", "cell or struct", "1099511627776"});

  // A struct of 2^16 × 2^16 elements with one field.
  std::string fields;
  PutU32(&fields, (4u << 16) | 5), PutU32(&fields, 8);  // Field name length 8 (small element).
  PutU32(&fields, 1), PutU32(&fields, 8), fields += std::string("abcdefg\0", 8);
  const std::string huge_struct =
      write("huge_struct.mat",
            CompressedElement(Deflate(MatrixElement(2, {1u << 16, 1u << 16}, "poses", fields))));
  ExpectErrorWith([&] { ReadYcbMeta(huge_struct); },
                  {huge_struct, "corrupt MAT file", "cell or struct"});

  // A double array whose data sub-element declares 1.5 GiB inside a compressed element.
  std::string data;
  PutU32(&data, 9), PutU32(&data, 0x60000000u);
  data += std::string(96, '\0');
  const std::string huge_data =
      write("huge_data.mat", CompressedElement(Deflate(MatrixElement(6, {3, 4}, "poses", data))));
  ExpectErrorWith([&] { ReadYcbMeta(huge_data); },
                  {huge_data, "corrupt MAT file", "declares 1610612736 bytes"});

  // A double array declaring 3 × 4 × 2^30 values with 96 bytes of data.
  std::string few;
  PutU32(&few, 9), PutU32(&few, 96);
  few += std::string(96, '\0');
  std::string factor_data;
  PutU32(&factor_data, 9), PutU32(&factor_data, 8);
  const double factor = 10000;
  factor_data += std::string(reinterpret_cast<const char*>(&factor), 8);
  const std::string factor_element =
      CompressedElement(Deflate(MatrixElement(6, {1, 1}, "factor_depth", factor_data)));
  const std::string huge_dims =
      write("huge_dims.mat", factor_element + CompressedElement(Deflate(MatrixElement(
                                                  6, {3, 4, 1u << 30}, "poses", few))));
  ExpectErrorWith([&] { ReadYcbMeta(huge_dims); }, {huge_dims, "'poses'", "declares more than"});

  // The inflated array tag declares more bytes than the stream inflates to.
  std::string short_array = MatrixElement(6, {3, 4}, "poses", few);
  short_array[6] = '\x01';  // 64 KiB more than it holds.
  const std::string overlong = write("overlong.mat", CompressedElement(Deflate(short_array)));
  ExpectErrorWith([&] { ReadYcbMeta(overlong); }, {overlong, "corrupt MAT file", "inflates to"});

  // A zlib bomb: 80 MiB of zeros (an array tag and its data) in about 80 KiB.
  std::string bomb_array;
  PutU32(&bomb_array, 14), PutU32(&bomb_array, 80u << 20);
  bomb_array += std::string(80u << 20, '\0');
  const std::string bomb = write("bomb.mat", CompressedElement(Deflate(bomb_array)));
  bomb_array.clear();
  bomb_array.shrink_to_fit();
  ASSERT_LT(std::filesystem::file_size(bomb), 200u << 10);
  ExpectErrorWith([&] { ReadYcbMeta(bomb); }, {bomb, "corrupt MAT file", "more than 64 MiB"});

  // Not a zlib stream; a zlib stream cut off inside the element; a stream of another element type.
  const std::string garbage = write("garbage.mat", CompressedElement(std::string(64, 'x')));
  ExpectErrorWith([&] { ReadYcbMeta(garbage); }, {garbage, "not a valid zlib stream"});
  const std::string stream = Deflate(MatrixElement(6, {3, 4}, "poses", few));
  const std::string cut =
      write("cut_stream.mat", CompressedElement(stream.substr(0, stream.size() / 2)));
  ExpectErrorWith([&] { ReadYcbMeta(cut); }, {cut, "not a valid zlib stream", "truncated"});
  std::string text_element;
  PutU32(&text_element, 16), PutU32(&text_element, 8), text_element += "abcdefgh";
  const std::string wrong_type = write("wrong_type.mat", CompressedElement(Deflate(text_element)));
  ExpectErrorWith([&] { ReadYcbMeta(wrong_type); }, {wrong_type, "type 16", "expected an array"});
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
