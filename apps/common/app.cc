#include "apps/common/app.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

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
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path temporary = target.string() + ".tmp";
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    SYMFM6D_CHECK(file.good(), path, ": cannot open for writing");
    file << text;
    file.flush();
    SYMFM6D_CHECK(file.good(), path, ": write failed (disk full?)");
  }
  std::error_code error;
  fs::rename(temporary, target, error);
  if (error) {
    fs::remove(temporary);
    SYMFM6D_THROW(path, ": cannot rename the temporary file (", error.message(), ")");
  }
}

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux.
}

}  // namespace symfm6d::apps
