// The scanned meshes of scripts/fetch_scans.sh for the mesh tests: data/scans/ of the source tree,
// or $SYMFM6D_SCANS_DIR. scripts/test.sh fetches them before ctest; a test that needs one and
// does not find it fails, saying to run the fetch script.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace symfm6d::mesh::testing {

/// The file names scripts/fetch_scans.sh writes.
inline const std::vector<std::string>& ScanFiles() {
  static const std::vector<std::string> files = {"armadillo.off", "bunny.obj",
                                                 "chinese_dragon.off"};
  return files;
}

inline std::string ScansDir() {
  const char* dir = std::getenv("SYMFM6D_SCANS_DIR");
  return dir != nullptr && *dir != '\0' ? dir : SYMFM6D_SOURCE_DIR "/data/scans";
}

/// Empty when `file` is in ScansDir(), else the failure message.
inline std::string MissingScan(const std::string& file) {
  const std::string path = ScansDir() + "/" + file;
  if (std::filesystem::is_regular_file(path)) return "";
  return path + " is missing: run `bash scripts/fetch_scans.sh` (scripts/test.sh does) or set " +
         "SYMFM6D_SCANS_DIR to the folder it wrote";
}

}  // namespace symfm6d::mesh::testing
