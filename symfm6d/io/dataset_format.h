// The dataset layouts symfm6d reads and writes.
#pragma once

#include <string>

namespace symfm6d::io {

/// bop: any BOP dataset (formats_metrics.md §1); ycbv: YCB-Video's own layout (io/ycb.h);
/// mvycb: MV-YCB SymMovCam (io/mvycb.h).
enum class DatasetFormat { kBop, kYcbv, kMvYcb };

/// "bop", "ycbv" or "mvycb"; throws core::Error naming `what` otherwise.
DatasetFormat ParseDatasetFormat(const std::string& text, const std::string& what);
const char* DatasetFormatName(DatasetFormat format);

}  // namespace symfm6d::io
