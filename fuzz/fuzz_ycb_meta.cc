// io::ReadYcbMeta on an arbitrary -meta.mat file (matio reads from a file only).
#include "symfm6d/core/check.h"
#include "symfm6d/io/ycb_meta.h"

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = symfm6d::fuzz::ScratchDir() + "/000001-meta.mat";
  symfm6d::fuzz::WriteBytes(path, data, size);
  try {
    symfm6d::io::ReadYcbMeta(path);
  } catch (const symfm6d::core::Error&) {
  }
  return 0;
}
