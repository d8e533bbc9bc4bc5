// The image readers of io/image_io.h (colour, 16-bit PNG, depth, label, mask) on an arbitrary
// file. They read the bytes and decode from memory; the file is the only entry point.
#include "symfm6d/core/check.h"
#include "symfm6d/io/image_io.h"

#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.h"

namespace {

template <typename F>
void Try(F&& read) {
  try {
    read();
  } catch (const symfm6d::core::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace io = symfm6d::io;
  const std::string path = symfm6d::fuzz::ScratchDir() + "/image.png";
  symfm6d::fuzz::WriteBytes(path, data, size);
  Try([&] { io::ReadColor(path); });
  Try([&] { io::ReadDepthPng(path, 1e-4); });
  Try([&] { io::ReadLabelPng(path); });
  Try([&] { io::ReadMaskPng(path); });
  return 0;
}
