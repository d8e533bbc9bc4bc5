#include "symfm6d/io/dataset_format.h"

#include "symfm6d/core/check.h"

namespace symfm6d::io {

DatasetFormat ParseDatasetFormat(const std::string& text, const std::string& what) {
  if (text == "bop") return DatasetFormat::kBop;
  if (text == "ycbv") return DatasetFormat::kYcbv;
  if (text == "mvycb") return DatasetFormat::kMvYcb;
  SYMFM6D_THROW(what, ": unknown dataset format '", text, "' (bop, ycbv or mvycb)");
}

const char* DatasetFormatName(DatasetFormat format) {
  switch (format) {
    case DatasetFormat::kBop:
      return "bop";
    case DatasetFormat::kYcbv:
      return "ycbv";
    case DatasetFormat::kMvYcb:
      return "mvycb";
  }
  return "?";
}

}  // namespace symfm6d::io
