// render::ParseSceneConfig on arbitrary YAML text.
#include "symfm6d/core/check.h"
#include "symfm6d/render/generator.h"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  symfm6d::render::SceneOptions options;
  try {
    symfm6d::render::ParseSceneConfig(text, "fuzz scene config", options);
  } catch (const symfm6d::core::Error&) {
  }
  return 0;
}
