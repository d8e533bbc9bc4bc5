// Reading the images of a frame (colour, depth, labels) with errors that name the file and the
// problem: a missing file, an empty, truncated or corrupt one, a wrong bit depth or channel count;
// and writing an image atomically.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace symfm6d::io {

/// Encodes `image` in the format of the path's extension (e.g. `.png`; OpenCV's BGR order) and
/// writes it atomically (core::WriteFileAtomic: complete or not at all), creating the parent
/// folders. Throws naming the file when the image is empty or cannot be encoded, or a folder or
/// the write fails.
void WriteImageAtomic(const std::string& path, const cv::Mat& image);

/// The bytes of a whole file; throws core::Error naming the file when it is missing, not a regular
/// file, unreadable or empty.
std::vector<unsigned char> ReadFileBytes(const std::string& path);

/// A colour image (PNG or JPEG) as CV_8UC3 in RGB channel order. Grey images are expanded to three
/// channels, an alpha channel is dropped. Throws when the file is missing, truncated (PNG without
/// IEND, JPEG without EOI), cannot be decoded or is not 8-bit.
cv::Mat ReadColor(const std::string& path);

/// A one-channel 16-bit PNG as stored (CV_16UC1). Throws on a missing, truncated or corrupt file
/// and when the image is not one-channel 16-bit.
cv::Mat ReadUint16Png(const std::string& path);

/// A depth PNG (one channel, uint16) converted to CV_32FC1 metres: value · `metres_per_unit`;
/// a raw 0 (missing depth) stays 0. YCB-Video: metres_per_unit = 1 / factor_depth
/// (raw 7500 / 10000 = 0.75 m); BOP: depth_scale / 1000 (depth_scale is mm per unit).
/// Throws as ReadUint16Png, and when `metres_per_unit` is not positive and finite.
cv::Mat ReadDepthPng(const std::string& path, double metres_per_unit);

/// A label PNG of class ids per pixel (0 = background), one channel, returned as stored:
/// CV_8UC1 or CV_16UC1. Throws on a missing or corrupt file or another type.
cv::Mat ReadLabelPng(const std::string& path);

/// A binary mask PNG (BOP mask/mask_visib) as CV_8UC1 with 0 / 255 (any non-zero becomes 255).
cv::Mat ReadMaskPng(const std::string& path);

/// One image of a frame and the file it came from, for size checks.
struct NamedImage {
  std::string path;
  const cv::Mat* image = nullptr;
};

/// Throws naming both files when the images of one frame do not all have the same width and
/// height (and, when `width`/`height` are > 0, when they differ from the camera's).
void CheckSameSize(const std::vector<NamedImage>& images, int width = 0, int height = 0);

}  // namespace symfm6d::io
