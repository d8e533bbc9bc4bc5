#include "symfm6d/io/ycb_meta.h"

#include "symfm6d/core/check.h"

#include <matio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>

#include <zlib.h>

namespace symfm6d::io {
namespace {

// matio reports problems through a log function; by default it prints to stderr. The messages are
// routed here and dropped: every failure is reported by our own checks with the file and field.
void QuietMatioLog(int /*log_level*/, char* /*message*/) {}

void InitMatioLogging() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("symfm6d", &QuietMatioLog); });
}

struct MatCloser {
  void operator()(mat_t* mat) const { Mat_Close(mat); }
};
struct VarFreer {
  void operator()(matvar_t* var) const { Mat_VarFree(var); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

// A real numeric MAT array converted to double, column-major.
struct NumericArray {
  std::vector<size_t> dims;
  std::vector<double> values;

  std::string Shape() const {
    std::ostringstream text;
    for (size_t i = 0; i < dims.size(); ++i) text << (i > 0 ? "x" : "") << dims[i];
    return text.str();
  }
  // Dimensions with trailing singleton dimensions beyond the second removed.
  std::vector<size_t> Squeezed() const {
    std::vector<size_t> d = dims;
    while (d.size() > 2 && d.back() == 1) d.pop_back();
    return d;
  }
};

// Converts the first `count` elements; throws when the variable holds fewer (a file whose
// header declares more elements than its data has) or elements of another size.
template <typename T>
void Convert(const matvar_t& var,
             size_t count,
             const std::string& path,
             const char* field,
             std::vector<double>* values) {
  if (count == 0) return;
  SYMFM6D_CHECK(var.data_size == static_cast<int>(sizeof(T)) && var.nbytes / sizeof(T) >= count,
                "meta file '", path, "': field '", field,
                "' holds fewer values than its shape (truncated file?)");
  const T* data = static_cast<const T*>(var.data);
  values->resize(count);
  for (size_t i = 0; i < count; ++i) (*values)[i] = static_cast<double>(data[i]);
}

// More values than any field of a meta file holds (poses: 12 per object).
constexpr size_t kMaxFieldValues = size_t{1} << 22;

std::optional<NumericArray> ReadNumeric(mat_t* mat,
                                        const std::string& path,
                                        const char* field,
                                        bool required) {
  // The header first: a corrupt (or compressed, bomb-like) file can declare a shape whose data
  // matio would allocate before reading; the fields of a meta file hold a few hundred values.
  if (VarPtr info{Mat_VarReadInfo(mat, field)}) {
    size_t count = 1;
    for (int i = 0; i < info->rank && info->dims != nullptr; ++i) {
      const size_t d = info->dims[i];
      SYMFM6D_CHECK(d == 0 || count <= kMaxFieldValues / d, "meta file '", path, "': field '",
                    field, "' declares more than ", kMaxFieldValues, " values (corrupt file?)");
      count *= d;
    }
  }
  VarPtr var(Mat_VarRead(mat, field));
  if (var == nullptr) {
    SYMFM6D_CHECK(!required, "meta file '", path, "': required field '", field,
                  "' is missing (or the file is truncated)");
    return std::nullopt;
  }
  SYMFM6D_CHECK(!var->isComplex, "meta file '", path, "': field '", field, "' is complex");
  NumericArray array;
  size_t count = 1;
  for (int i = 0; i < var->rank; ++i) {
    array.dims.push_back(var->dims[i]);
    SYMFM6D_CHECK(var->dims[i] == 0 || count <= kMaxFieldValues / var->dims[i], "meta file '", path,
                  "': field '", field, "' declares more than ", kMaxFieldValues,
                  " values (corrupt file?)");
    count *= var->dims[i];
  }
  SYMFM6D_CHECK(count == 0 || var->data != nullptr, "meta file '", path, "': field '", field,
                "' has no data (truncated file?)");
  switch (var->class_type) {
    case MAT_C_DOUBLE:
      Convert<double>(*var, count, path, field, &array.values);
      break;
    case MAT_C_SINGLE:
      Convert<float>(*var, count, path, field, &array.values);
      break;
    case MAT_C_INT8:
      Convert<int8_t>(*var, count, path, field, &array.values);
      break;
    case MAT_C_UINT8:
      Convert<uint8_t>(*var, count, path, field, &array.values);
      break;
    case MAT_C_INT16:
      Convert<int16_t>(*var, count, path, field, &array.values);
      break;
    case MAT_C_UINT16:
      Convert<uint16_t>(*var, count, path, field, &array.values);
      break;
    case MAT_C_INT32:
      Convert<int32_t>(*var, count, path, field, &array.values);
      break;
    case MAT_C_UINT32:
      Convert<uint32_t>(*var, count, path, field, &array.values);
      break;
    case MAT_C_INT64:
      Convert<int64_t>(*var, count, path, field, &array.values);
      break;
    case MAT_C_UINT64:
      Convert<uint64_t>(*var, count, path, field, &array.values);
      break;
    default:
      SYMFM6D_THROW("meta file '", path, "': field '", field,
                    "' is not a numeric array (MATLAB class id ", static_cast<int>(var->class_type),
                    ")");
  }
  for (double value : array.values) {
    SYMFM6D_CHECK(std::isfinite(value), "meta file '", path, "': field '", field,
                  "' contains NaN or Inf");
  }
  return array;
}

// Element (i, j, k) of a column-major array with leading dimensions d0, d1.
double At(const NumericArray& a, size_t i, size_t j, size_t k = 0) {
  return a.values[i + j * a.dims[0] + k * a.dims[0] * a.dims[1]];
}

bool IsMatrix(const NumericArray& a, size_t rows, size_t cols) {
  const std::vector<size_t> d = a.Squeezed();
  return d.size() == 2 && d[0] == rows && d[1] == cols;
}

// A vector of `n` values stored as n×1 or 1×n.
bool IsVector(const NumericArray& a, size_t n) {
  const std::vector<size_t> d = a.Squeezed();
  return d.size() == 2 && ((d[0] == n && d[1] == 1) || (d[0] == 1 && d[1] == n));
}

Eigen::MatrixXd ToMatrix(const NumericArray& a, size_t rows, size_t cols, size_t k = 0) {
  Eigen::MatrixXd m(rows, cols);
  for (size_t i = 0; i < rows; ++i) {
    for (size_t j = 0; j < cols; ++j) m(i, j) = At(a, i, j, k);
  }
  return m;
}

std::string FieldWhat(const std::string& path, const std::string& field) {
  return "meta file '" + path + "': field '" + field + "'";
}

// ---- writing ----

matvar_t* CreateVar(const char* name,
                    MatClass mat_class,
                    std::vector<size_t> dims,
                    const std::vector<double>& values,
                    std::vector<std::vector<unsigned char>>* storage) {
  enum matio_classes class_type = MAT_C_DOUBLE;
  enum matio_types data_type = MAT_T_DOUBLE;
  size_t element = sizeof(double);
  switch (mat_class) {
    case MatClass::kDouble:
      break;
    case MatClass::kSingle:
      class_type = MAT_C_SINGLE, data_type = MAT_T_SINGLE, element = sizeof(float);
      break;
    case MatClass::kUint8:
      class_type = MAT_C_UINT8, data_type = MAT_T_UINT8, element = 1;
      break;
    case MatClass::kUint16:
      class_type = MAT_C_UINT16, data_type = MAT_T_UINT16, element = 2;
      break;
    case MatClass::kInt32:
      class_type = MAT_C_INT32, data_type = MAT_T_INT32, element = 4;
      break;
  }
  storage->emplace_back(std::max<size_t>(1, values.size() * element));
  unsigned char* bytes = storage->back().data();
  for (size_t i = 0; i < values.size(); ++i) {
    const double v = values[i];
    switch (mat_class) {
      case MatClass::kDouble:
        reinterpret_cast<double*>(bytes)[i] = v;
        break;
      case MatClass::kSingle:
        reinterpret_cast<float*>(bytes)[i] = static_cast<float>(v);
        break;
      case MatClass::kUint8:
        bytes[i] = static_cast<uint8_t>(std::lround(v));
        break;
      case MatClass::kUint16:
        reinterpret_cast<uint16_t*>(bytes)[i] = static_cast<uint16_t>(std::lround(v));
        break;
      case MatClass::kInt32:
        reinterpret_cast<int32_t*>(bytes)[i] = static_cast<int32_t>(std::lround(v));
        break;
    }
  }
  return Mat_VarCreate(name, class_type, data_type, static_cast<int>(dims.size()), dims.data(),
                       bytes, MAT_F_DONT_COPY_DATA);
}

// Column-major values of a matrix.
std::vector<double> ColumnMajor(const Eigen::MatrixXd& m) {
  return std::vector<double>(m.data(), m.data() + m.size());  // Eigen is column-major.
}

// More inflated bytes than the compressed variables of any meta file hold (YCB-Video's largest
// field, an optional 480×640 vertmap, inflates to a few MiB). A compressed element is inflated
// here, bounded by this budget for the whole file, before matio sees it: matio inflates as much as
// the stream holds and allocates what the inflated tags declare.
constexpr size_t kMaxInflatedBytes = size_t{64} << 20;

// Validates the structure of a MAT v5 file. The 8-byte tag (type, byte count) of every data
// element and of the sub-elements of arrays (flags, dimensions, name, data; nested arrays of cells
// and structs) is checked against the bytes that hold it, and so is the element count of cells
// and structs (matio allocates one pointer per element before reading them): matio allocates what
// a tag declares before reading, so one corrupt size would be a multi-GiB allocation.
class Mat5Checker {
 public:
  Mat5Checker(const std::string& path, bool little) : path_(path), little_(little) {}

  uint32_t U32(const unsigned char* b) const {
    return little_ ? (uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 |
                      uint32_t(b[3]) << 24)
                   : (uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 |
                      uint32_t(b[0]) << 24);
  }

  // The sub-elements of the array data[begin, end) of top-level element `element`.
  void CheckArray(const unsigned char* data, size_t begin, size_t end, int element, int depth) {
    SYMFM6D_CHECK(depth < 16, "meta file '", path_, "': corrupt MAT file (element ", element,
                  " nests arrays too deeply)");
    size_t at = begin;
    int index = 0;  // Sub-element: 0 flags, 1 dimensions, 2 name, then class-specific parts.
    int mat_class = 0;
    uint64_t num_elements = 1;
    uint32_t field_name_length = 0;
    while (at + 8 <= end) {
      const uint32_t tag = U32(data + at);
      uint64_t size = 0;
      size_t payload = at + 8;
      if (tag >> 16 != 0) {  // Small data element: type, size <= 4 and data in 8 bytes.
        size = tag >> 16;
        payload = at + 4;
        SYMFM6D_CHECK(size <= 4, "meta file '", path_, "': corrupt MAT file (element ", element,
                      " at byte ", at, " has a small data element of ", size, " bytes)");
      } else {
        size = U32(data + at + 4);
        SYMFM6D_CHECK(at + 8 + size <= end, "meta file '", path_, "': corrupt MAT file (element ",
                      element, ": the part at byte ", at, " declares ", size,
                      " bytes, more than the element holds)");
      }
      const uint32_t type = tag >> 16 != 0 ? (tag & 0xffff) : tag;
      // matio reads the first three parts at fixed places: 8 bytes of flags (miUINT32), then the
      // dimensions (miINT32), then the name (miINT8); a flags part of another size would make it
      // read a dimensions tag out of the flags' data.
      const bool layout_ok = index == 0 ? type == 6 && size == 8 && tag >> 16 == 0
                             : index == 1
                                 ? type == 5 && size % 4 == 0 && size >= 8 && tag >> 16 == 0
                             : index == 2 ? type == 1
                                          : true;
      SYMFM6D_CHECK(layout_ok, "meta file '", path_, "': corrupt MAT file (element ", element,
                    ": the ",
                    index == 0   ? "array flags"
                    : index == 1 ? "dimensions"
                                 : "name",
                    " part at byte ", at, " has type ", type, " and ", size, " bytes; expected ",
                    index == 0   ? "miUINT32, 8 bytes"
                    : index == 1 ? "miINT32, a multiple of 4 bytes, at least 8"
                                 : "miINT8");
      if (index == 0) mat_class = static_cast<int>(U32(data + payload) & 0xff);
      if (index == 1) {  // Dimensions: int32 values.
        for (uint64_t i = 0; i + 4 <= size; i += 4) {
          const uint64_t d = U32(data + payload + i);
          constexpr uint64_t kCap = uint64_t{1} << 40;  // Far more than any file holds.
          num_elements = d == 0 || num_elements == 0 ? 0
                         : d > kCap / num_elements   ? kCap
                                                     : num_elements * d;
        }
        // Cells and structs: every element is a nested array of at least an 8-byte tag.
        if (mat_class == 1 || mat_class == 2 || mat_class == 3) {
          SYMFM6D_CHECK(num_elements <= (end - begin) / 8, "meta file '", path_,
                        "': corrupt MAT file (element ", element,
                        " declares a cell or struct "
                        "array of ",
                        num_elements, " elements, more than its ", end - begin, " bytes can hold)");
        }
      }
      if ((mat_class == 2 || mat_class == 3) && index == (mat_class == 2 ? 3 : 4) && size >= 4) {
        field_name_length = U32(data + payload);
      }
      if ((mat_class == 2 || mat_class == 3) && index == (mat_class == 2 ? 4 : 5) &&
          field_name_length > 0) {
        const uint64_t fields = size / field_name_length;
        SYMFM6D_CHECK(fields == 0 || num_elements <= (end - begin) / 8 / fields, "meta file '",
                      path_, "': corrupt MAT file (element ", element, " declares a struct of ",
                      num_elements, " elements with ", fields, " fields, more than its ",
                      end - begin, " bytes can hold)");
      }
      if (type == 14) CheckArray(data, payload, payload + size, element, depth + 1);
      at = tag >> 16 != 0
               ? at + 8
               : static_cast<size_t>(std::min<uint64_t>(end, (at + 8 + size + 7) / 8 * 8));
      ++index;
    }
    SYMFM6D_CHECK(begin == end || index >= 3, "meta file '", path_, "': corrupt MAT file (element ",
                  element, ": an array of ", end - begin,
                  " bytes without flags, dimensions and name)");
  }

  // A compressed element data[begin, end): inflated (within the file's budget) and checked as the
  // array it holds.
  void CheckCompressed(const unsigned char* data, size_t begin, size_t end, int element) {
    std::vector<unsigned char> inflated = Inflate(data + begin, end - begin, element);
    SYMFM6D_CHECK(inflated.size() >= 8, "meta file '", path_,
                  "': corrupt MAT file (compressed "
                  "element ",
                  element, " inflates to ", inflated.size(), " bytes, no data element)");
    const uint32_t type = U32(inflated.data());
    const uint64_t size = U32(inflated.data() + 4);
    SYMFM6D_CHECK(type == 14, "meta file '", path_, "': corrupt MAT file (compressed element ",
                  element, " holds a data element of type ", type, ", expected an array)");
    SYMFM6D_CHECK(8 + size <= inflated.size(), "meta file '", path_,
                  "': corrupt MAT file (compressed element ", element, " declares an array of ",
                  size, " bytes, its data inflates to ", inflated.size() - 8, ")");
    CheckArray(inflated.data(), 8, 8 + size, element, 0);
  }

 private:
  std::vector<unsigned char> Inflate(const unsigned char* in, size_t size, int element) {
    z_stream stream{};
    SYMFM6D_CHECK(inflateInit(&stream) == Z_OK, "meta file '", path_,
                  "': cannot initialise zlib to inflate compressed element ", element);
    std::vector<unsigned char> out;
    stream.next_in = const_cast<unsigned char*>(in);
    stream.avail_in = static_cast<uInt>(std::min<size_t>(size, std::numeric_limits<uInt>::max()));
    int status = Z_OK;
    while (status == Z_OK) {
      const size_t chunk = std::max<size_t>(4096, out.size());
      const size_t room = kMaxInflatedBytes - inflated_total_ - out.size();
      if (room == 0) break;
      const size_t old = out.size();
      out.resize(old + std::min(chunk, room));
      stream.next_out = out.data() + old;
      stream.avail_out = static_cast<uInt>(out.size() - old);
      status = inflate(&stream, Z_NO_FLUSH);
      out.resize(out.size() - stream.avail_out);
    }
    inflateEnd(&stream);
    SYMFM6D_CHECK(status == Z_STREAM_END || status == Z_OK, "meta file '", path_,
                  "': corrupt MAT file (compressed element ", element,
                  " is not a valid zlib stream: ", stream.msg != nullptr ? stream.msg : "truncated",
                  ")");
    SYMFM6D_CHECK(status == Z_STREAM_END, "meta file '", path_,
                  "': corrupt MAT file (compressed element ", element, " inflates to more than ",
                  kMaxInflatedBytes >> 20, " MiB",
                  inflated_total_ > 0 ? " together with the elements before it" : "",
                  "; a meta file holds a few KiB)");
    inflated_total_ += out.size();
    return out;
  }

  const std::string& path_;
  bool little_;
  size_t inflated_total_ = 0;
};

// A MAT v5 file is a 128-byte header and a sequence of top-level data elements, each an 8-byte tag
// (type, byte count) and its data: arrays (miMATRIX) or zlib-compressed arrays (miCOMPRESSED).
// matio silently stops at a truncated element, so a cut-off file would lose its last fields
// without an error; this walks the tags, reports such a file and checks every element's structure
// (Mat5Checker). MAT v7.3 (HDF5) files are left to matio.
void CheckMat5Complete(const std::string& path) {
  std::ifstream stream(path, std::ios::binary);
  SYMFM6D_CHECK(stream.good(), "meta file '", path, "' cannot be opened for reading");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(stream)),
                                   std::istreambuf_iterator<char>());
  // Without the 128-byte header matio falls back to MAT v4, whose header fields it trusts:
  // a few bytes of garbage became a multi-GiB allocation. YCB-Video writes MAT v5.
  SYMFM6D_CHECK(bytes.size() >= 128, "meta file '", path,
                "' cannot be opened as a MAT file (shorter than the 128-byte MAT v5 header: "
                "truncated or not a .mat)");
  const unsigned char* header = bytes.data();
  const bool little = header[126] == 'I' && header[127] == 'M';
  const bool big = header[126] == 'M' && header[127] == 'I';
  SYMFM6D_CHECK(little || big, "meta file '", path,
                "' cannot be opened as a MAT file (no MAT v5 / v7.3 header; corrupt, or MAT v4, "
                "which is not supported)");
  const uint16_t version = little ? static_cast<uint16_t>(header[124] | header[125] << 8)
                                  : static_cast<uint16_t>(header[124] << 8 | header[125]);
  if (version != 0x0100) return;  // Not v5 (v7.3 is 0x0200).
  Mat5Checker checker(path, little);
  size_t offset = 128;
  int element = 0;
  while (offset + 8 <= bytes.size()) {
    const uint32_t type = checker.U32(bytes.data() + offset);
    const uint64_t count = checker.U32(bytes.data() + offset + 4);
    SYMFM6D_CHECK(type == 14 || type == 15, "meta file '", path, "': corrupt MAT file (element ",
                  element, " at byte ", offset, " has type ", type, ")");
    const uint64_t end = offset + 8 + count;
    SYMFM6D_CHECK(end <= bytes.size(), "meta file '", path, "': truncated MAT file (element ",
                  element, " needs ", end, " bytes, the file has ", bytes.size(), ")");
    if (type == 14) {
      checker.CheckArray(bytes.data(), offset + 8, end, element, 0);
    } else {
      checker.CheckCompressed(bytes.data(), offset + 8, end, element);
    }
    offset = static_cast<size_t>(type == 14 ? (end + 7) / 8 * 8 : end);
    ++element;
  }
  SYMFM6D_CHECK(offset >= bytes.size(), "meta file '", path,
                "': truncated MAT file (the tag of element ", element, " is cut off)");
}

}  // namespace

YcbMeta ReadYcbMeta(const std::string& path) {
  InitMatioLogging();
  std::error_code error;
  SYMFM6D_CHECK(std::filesystem::is_regular_file(path, error), "meta file '", path,
                "' does not exist");
  CheckMat5Complete(path);
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  SYMFM6D_CHECK(mat != nullptr, "meta file '", path,
                "' cannot be opened as a MAT file (corrupt, truncated or not a .mat)");
  YcbMeta meta;

  const NumericArray factor = *ReadNumeric(mat.get(), path, "factor_depth", true);
  SYMFM6D_CHECK(factor.values.size() == 1, FieldWhat(path, "factor_depth"), " has shape ",
                factor.Shape(), ", expected 1x1");
  meta.factor_depth = factor.values[0];
  SYMFM6D_CHECK(meta.factor_depth > 0, FieldWhat(path, "factor_depth"), " must be positive, got ",
                meta.factor_depth);

  const NumericArray poses = *ReadNumeric(mat.get(), path, "poses", true);
  const std::vector<size_t> pose_dims = poses.Squeezed();
  const bool pose_shape_ok =
      pose_dims.size() >= 2 && pose_dims.size() <= 3 && pose_dims[0] == 3 && pose_dims[1] == 4;
  SYMFM6D_CHECK(pose_shape_ok, FieldWhat(path, "poses"), " has shape ", poses.Shape(),
                ", expected 3x4xN (3x4 for one object)");
  const size_t n = pose_dims.size() == 3 ? pose_dims[2] : 1;

  const NumericArray cls = *ReadNumeric(mat.get(), path, "cls_indexes", true);
  SYMFM6D_CHECK(IsVector(cls, n) || (n == 0 && cls.values.empty()), FieldWhat(path, "cls_indexes"),
                " has shape ", cls.Shape(), ", expected ", n,
                "x1 (one class per pose in 'poses', which holds ", n, ")");
  for (size_t k = 0; k < n; ++k) {
    const double id = cls.values[k];
    SYMFM6D_CHECK(id >= 1 && id == std::floor(id) && id < 1e6, FieldWhat(path, "cls_indexes"),
                  " entry ", k, " is ", id, ", expected a positive integer (1-based class id)");
    meta.cls_indexes.push_back(static_cast<int>(id));
    meta.cam_from_obj.push_back(geometry::Rigid3d::FromMatrix(
        ToMatrix(poses, 3, 4, k), FieldWhat(path, "poses") + " object " + std::to_string(k)));
  }

  if (const auto K = ReadNumeric(mat.get(), path, "intrinsic_matrix", false)) {
    SYMFM6D_CHECK(IsMatrix(*K, 3, 3), FieldWhat(path, "intrinsic_matrix"), " has shape ",
                  K->Shape(), ", expected 3x3");
    meta.camera = geometry::PinholeCamera::FromMatrix(ToMatrix(*K, 3, 3), 640, 480,
                                                      FieldWhat(path, "intrinsic_matrix"));
  }
  if (const auto rt = ReadNumeric(mat.get(), path, "rotation_translation_matrix", false)) {
    SYMFM6D_CHECK(IsMatrix(*rt, 3, 4), FieldWhat(path, "rotation_translation_matrix"),
                  " has shape ", rt->Shape(), ", expected 3x4");
    meta.cam_from_world = geometry::Rigid3d::FromMatrix(
        ToMatrix(*rt, 3, 4), FieldWhat(path, "rotation_translation_matrix"));
  }
  if (const auto center = ReadNumeric(mat.get(), path, "center", false)) {
    SYMFM6D_CHECK(IsMatrix(*center, n, 2) || (n == 0 && center->values.empty()),
                  FieldWhat(path, "center"), " has shape ", center->Shape(), ", expected ", n,
                  "x2");
    meta.center = ToMatrix(*center, n, 2).transpose();
  }
  return meta;
}

void WriteYcbMeta(const std::string& path,
                  const YcbMeta& meta,
                  const YcbMetaWriteOptions& options) {
  InitMatioLogging();
  const size_t n = meta.cls_indexes.size();
  SYMFM6D_CHECK(meta.cam_from_obj.size() == n, "WriteYcbMeta '", path, "': ", n, " class ids but ",
                meta.cam_from_obj.size(), " poses");
  SYMFM6D_CHECK(!meta.center || static_cast<size_t>(meta.center->cols()) == n, "WriteYcbMeta '",
                path, "': center has ", meta.center ? meta.center->cols() : 0,
                " columns, expected ", n);
  MatPtr mat(Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5));
  SYMFM6D_CHECK(mat != nullptr, "WriteYcbMeta: cannot create '", path, "'");
  const enum matio_compression compression =
      options.compress ? MAT_COMPRESSION_ZLIB : MAT_COMPRESSION_NONE;
  std::vector<std::vector<unsigned char>> storage;
  auto write = [&](const char* name, MatClass mat_class, std::vector<size_t> dims,
                   const std::vector<double>& values) {
    VarPtr var(CreateVar(name, mat_class, std::move(dims), values, &storage));
    SYMFM6D_CHECK(var != nullptr, "WriteYcbMeta '", path, "': cannot create field '", name, "'");
    SYMFM6D_CHECK(Mat_VarWrite(mat.get(), var.get(), compression) == 0, "WriteYcbMeta '", path,
                  "': cannot write field '", name, "'");
  };

  write("factor_depth", options.factor_depth_class, {1, 1}, {meta.factor_depth});
  std::vector<double> cls(meta.cls_indexes.begin(), meta.cls_indexes.end());
  write("cls_indexes", options.cls_indexes_class, {n, 1}, cls);
  std::vector<double> poses;
  poses.reserve(12 * n);
  for (const geometry::Rigid3d& pose : meta.cam_from_obj) {
    const std::vector<double> block = ColumnMajor(pose.ToMatrix3x4());
    poses.insert(poses.end(), block.begin(), block.end());
  }
  if (n == 1) {
    write("poses", MatClass::kDouble, {3, 4}, poses);  // MATLAB drops the trailing singleton.
  } else {
    write("poses", MatClass::kDouble, {3, 4, n}, poses);
  }
  if (meta.camera) {
    write("intrinsic_matrix", MatClass::kDouble, {3, 3}, ColumnMajor(meta.camera->K()));
  }
  if (meta.cam_from_world) {
    write("rotation_translation_matrix", MatClass::kDouble, {3, 4},
          ColumnMajor(meta.cam_from_world->ToMatrix3x4()));
  }
  if (meta.center) {
    write("center", MatClass::kDouble, {n, 2}, ColumnMajor(meta.center->transpose()));
  }
  SYMFM6D_CHECK(Mat_Close(mat.release()) == 0, "WriteYcbMeta: cannot close '", path, "'");
}

}  // namespace symfm6d::io
