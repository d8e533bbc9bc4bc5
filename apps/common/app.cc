#include "apps/common/app.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/core/logging.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>

#include <malloc.h>
#include <sys/resource.h>

namespace symfm6d::apps {

void CommonFlags::Add(CLI::App* app) {
  app->add_option("--log-level", log_level, "debug, info, warning, error or off")
      ->capture_default_str();
  app->add_option("--seed", seed, "seed of every random generator")->capture_default_str();
  app->add_option("--device", device, "cpu, cuda or cuda:N")->capture_default_str();
}

int RunApp(CLI::App* app, int argc, char** argv, const std::function<void()>& body) {
  try {
    app->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app->exit(e);
  }
  // Keep freed buffers in the heap instead of returning them to the system: every training step
  // and every rendered view frees and reallocates the same large tensors and images, and fresh
  // pages cost more in page faults than the work (measured: a CPU training step's forward pass
  // 1.5 s → 0.65 s).
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  try {
    body();
    return 0;
  } catch (const core::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
  }
  return 1;
}

void WriteFileAtomic(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path());
  core::WriteFileAtomic(path, text);
}

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux.
}

}  // namespace symfm6d::apps
