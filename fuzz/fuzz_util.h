// Helpers shared by the fuzz targets: one scratch folder per process and whole-file writes.
// Readers reject bad input by throwing symfm6d::core::Error; the targets catch exactly that, so
// any other exception escaping, a crash or a sanitizer report is a finding.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace symfm6d::fuzz {

/// A per-process scratch folder under $TMPDIR (or /tmp), created on first use.
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr ? tmp : "/tmp") + "/symfm6d_fuzz_XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) std::abort();
    return pattern;
  }();
  return dir;
}

/// Writes `size` bytes to `path`, replacing it.
inline void WriteBytes(const std::string& path, const uint8_t* data, size_t size) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, file) != size) std::abort();
  std::fclose(file);
}

}  // namespace symfm6d::fuzz
