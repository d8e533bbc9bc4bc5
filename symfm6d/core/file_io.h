// Writing files so that a reader never sees a half-written one.
#pragma once

#include <string>

namespace symfm6d::core {

/// Writes `content` to `path` through `path.tmp` and a rename; the parent folder must exist.
/// On failure (cannot open, disk full, rename) the temporary file is removed, an existing `path`
/// is untouched, and core::Error names the file.
void WriteFileAtomic(const std::string& path, const std::string& content);

}  // namespace symfm6d::core
