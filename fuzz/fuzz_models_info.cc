// geometry::ParseBopModelsInfo on arbitrary text (a BOP models_info.json).
#include "symfm6d/core/check.h"
#include "symfm6d/geometry/symmetry.h"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    symfm6d::geometry::ParseBopModelsInfo(text, "fuzz models_info.json");
  } catch (const symfm6d::core::Error&) {
  }
  return 0;
}
