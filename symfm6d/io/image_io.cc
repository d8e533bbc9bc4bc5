#include "symfm6d/io/image_io.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace symfm6d::io {
namespace {

bool IsPng(const std::vector<unsigned char>& bytes) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kSignature, 8) == 0;
}

bool IsJpeg(const std::vector<unsigned char>& bytes) {
  return bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
}

// A complete PNG ends with the IEND chunk; a complete JPEG with the EOI marker FF D9. Both may be
// followed by a little padding, so the end is searched in the last 64 bytes.
void CheckComplete(const std::vector<unsigned char>& bytes, const std::string& path) {
  const size_t tail = std::min<size_t>(bytes.size(), 64);
  const auto begin = bytes.end() - static_cast<std::ptrdiff_t>(tail);
  if (IsPng(bytes)) {
    static const unsigned char kIend[4] = {'I', 'E', 'N', 'D'};
    SYMFM6D_CHECK(std::search(begin, bytes.end(), kIend, kIend + 4) != bytes.end(), "image '", path,
                  "': truncated PNG file (no IEND chunk at its end)");
  } else if (IsJpeg(bytes)) {
    static const unsigned char kEoi[2] = {0xFF, 0xD9};
    SYMFM6D_CHECK(std::search(begin, bytes.end(), kEoi, kEoi + 2) != bytes.end(), "image '", path,
                  "': truncated JPEG file (no end-of-image marker)");
  }
}

// More pixels than any camera image (8192 x 8192). A corrupt header can declare up to 2^31 x 2^31;
// OpenCV would allocate what OpenCV's own limit (2^30 pixels, 3 GiB for RGB) lets through.
constexpr uint64_t kMaxImagePixels = uint64_t{1} << 26;

uint32_t BigEndian(const std::vector<unsigned char>& b, size_t at, int bytes) {
  uint32_t value = 0;
  for (int i = 0; i < bytes; ++i) value = value << 8 | b[at + i];
  return value;
}

// The width × height a PNG (IHDR) or baseline / progressive JPEG (SOFn) header declares;
// 0 when the format is another one or the header cannot be found.
uint64_t DeclaredPixels(const std::vector<unsigned char>& b) {
  if (IsPng(b)) {
    if (b.size() < 24) return 0;
    return uint64_t{BigEndian(b, 16, 4)} * BigEndian(b, 20, 4);
  }
  if (!IsJpeg(b)) return 0;
  size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xFF) return 0;
    const unsigned char marker = b[i + 1];
    if (marker == 0xFF) {  // Fill byte.
      ++i;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // No length field.
      i += 2;
      continue;
    }
    if (marker == 0xDA || marker == 0xD9) return 0;  // Scan data or end without a frame header.
    const size_t length = BigEndian(b, i + 2, 2);
    const bool frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame) {
      if (i + 9 > b.size()) return 0;
      return uint64_t{BigEndian(b, i + 5, 2)} * BigEndian(b, i + 7, 2);
    }
    i += 2 + length;
  }
  return 0;
}

cv::Mat Decode(const std::string& path, int flags) {
  const std::vector<unsigned char> bytes = ReadFileBytes(path);
  CheckComplete(bytes, path);
  const uint64_t pixels = DeclaredPixels(bytes);
  SYMFM6D_CHECK(pixels <= kMaxImagePixels, "image '", path, "': its header declares ", pixels,
                " pixels, more than the ", kMaxImagePixels, " accepted (corrupt file?)");
  cv::Mat image;
  try {
    image = cv::imdecode(bytes, flags);
  } catch (const cv::Exception& e) {
    SYMFM6D_THROW("image '", path, "': cannot be decoded (", e.what(), ")");
  }
  SYMFM6D_CHECK(!image.empty(), "image '", path,
                "': cannot be decoded (corrupt file or not an image format OpenCV reads)");
  return image;
}

std::string DepthName(int depth) {
  switch (depth) {
    case CV_8U:
      return "8-bit unsigned";
    case CV_8S:
      return "8-bit signed";
    case CV_16U:
      return "16-bit unsigned";
    case CV_16S:
      return "16-bit signed";
    case CV_32S:
      return "32-bit integer";
    case CV_32F:
      return "32-bit float";
    case CV_64F:
      return "64-bit float";
    default:
      return "unknown depth";
  }
}

}  // namespace

std::vector<unsigned char> ReadFileBytes(const std::string& path) {
  std::error_code error;
  SYMFM6D_CHECK(std::filesystem::exists(path, error), "file '", path, "' does not exist");
  SYMFM6D_CHECK(std::filesystem::is_regular_file(path, error), "file '", path,
                "' is not a regular file");
  std::ifstream stream(path, std::ios::binary);
  SYMFM6D_CHECK(stream.good(), "file '", path, "' cannot be opened for reading");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(stream)),
                                   std::istreambuf_iterator<char>());
  SYMFM6D_CHECK(!stream.bad(), "file '", path, "': read error");
  SYMFM6D_CHECK(!bytes.empty(), "file '", path, "' is empty");
  return bytes;
}

cv::Mat ReadColor(const std::string& path) {
  const cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED);
  SYMFM6D_CHECK(image.depth() == CV_8U, "colour image '", path,
                "': expected 8 bits per channel, got ", DepthName(image.depth()));
  cv::Mat rgb;
  switch (image.channels()) {
    case 1:
      cv::cvtColor(image, rgb, cv::COLOR_GRAY2RGB);
      break;
    case 3:
      cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
      break;
    case 4:
      cv::cvtColor(image, rgb, cv::COLOR_BGRA2RGB);
      break;
    default:
      SYMFM6D_THROW("colour image '", path, "': unsupported channel count ", image.channels());
  }
  return rgb;
}

cv::Mat ReadUint16Png(const std::string& path) {
  const cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED);
  SYMFM6D_CHECK(image.depth() == CV_16U, "image '", path, "': expected a 16-bit unsigned PNG, got ",
                DepthName(image.depth()));
  SYMFM6D_CHECK(image.channels() == 1, "image '", path, "': expected one channel, got ",
                image.channels());
  return image;
}

cv::Mat ReadDepthPng(const std::string& path, double metres_per_unit) {
  SYMFM6D_CHECK(std::isfinite(metres_per_unit) && metres_per_unit > 0, "depth image '", path,
                "': the depth scale must be positive and finite, got ", metres_per_unit);
  const cv::Mat raw = ReadUint16Png(path);
  cv::Mat depth;
  raw.convertTo(depth, CV_32F, metres_per_unit);
  return depth;
}

cv::Mat ReadLabelPng(const std::string& path) {
  const cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED);
  SYMFM6D_CHECK(image.depth() == CV_8U || image.depth() == CV_16U, "label image '", path,
                "': expected 8- or 16-bit unsigned class ids, got ", DepthName(image.depth()));
  SYMFM6D_CHECK(image.channels() == 1, "label image '", path, "': expected one channel, got ",
                image.channels());
  return image;
}

cv::Mat ReadMaskPng(const std::string& path) {
  const cv::Mat image = Decode(path, cv::IMREAD_UNCHANGED);
  SYMFM6D_CHECK(image.channels() == 1, "mask image '", path, "': expected one channel, got ",
                image.channels());
  cv::Mat mask;
  cv::compare(image, 0, mask, cv::CMP_NE);  // 255 where non-zero, CV_8U.
  return mask;
}

void CheckSameSize(const std::vector<NamedImage>& images, int width, int height) {
  for (const NamedImage& named : images) {
    SYMFM6D_CHECK(named.image != nullptr && !named.image->empty(), "image '", named.path,
                  "' is empty");
    const cv::Mat& image = *named.image;
    const NamedImage& first = images.front();
    SYMFM6D_CHECK(image.cols == first.image->cols && image.rows == first.image->rows,
                  "images of one frame differ in size: '", first.path, "' is ", first.image->cols,
                  "x", first.image->rows, " but '", named.path, "' is ", image.cols, "x",
                  image.rows);
    if (width > 0 && height > 0) {
      SYMFM6D_CHECK(image.cols == width && image.rows == height, "image '", named.path, "' is ",
                    image.cols, "x", image.rows, " but the camera is ", width, "x", height);
    }
  }
}

void WriteImageAtomic(const std::string& path, const cv::Mat& image) {
  SYMFM6D_CHECK(!image.empty(), path, ": cannot write an empty image");
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) {
    std::error_code error;
    std::filesystem::create_directories(parent, error);
    SYMFM6D_CHECK(!error && std::filesystem::is_directory(parent), path,
                  ": cannot create the folder '", parent.string(), "': ", error.message());
  }
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(std::filesystem::path(path).extension().string(), image, bytes);
  } catch (const cv::Exception& e) {
    SYMFM6D_THROW(path, ": cannot encode image (", e.what(), ")");
  }
  SYMFM6D_CHECK(ok, path, ": cannot encode image");
  core::WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace symfm6d::io
