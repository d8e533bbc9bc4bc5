// What every app shares: the top-level error handler, common flags, small file helpers.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace symfm6d::apps {

/// Flags every app has: --log-level, --seed, --device.
struct CommonFlags {
  std::string log_level = "info";
  uint64_t seed = 0;
  std::string device = "cpu";
  void Add(CLI::App* app);
};

/// Runs `body` after parsing; returns the process exit code. CLI errors print usage (exit 2 for
/// bad flags), symfm6d::core::Error and std::exception print one "error: ..." line (exit 1).
/// Before `body`, glibc's allocator is told to keep freed memory (no mmap, no trimming).
int RunApp(CLI::App* app, int argc, char** argv, const std::function<void()>& body);

/// core::WriteFileAtomic after creating the parent folders.
void WriteFileAtomic(const std::string& path, const std::string& text);

/// Peak resident set size of this process so far, in MiB.
double PeakRssMiB();

}  // namespace symfm6d::apps
