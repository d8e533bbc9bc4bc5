// Shared by the app tests: run an app as a process, read its JSON, fresh folders.
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/wait.h>

namespace symfm6d::apps::testing_util {

struct RunResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together.
};

/// Runs SYMFM6D_APPS_DIR/app with `args` (a shell command line) and collects its output.
inline RunResult RunApp(const std::string& app, const std::string& args) {
  const std::string command = std::string(SYMFM6D_APPS_DIR) + "/" + app + " " + args + " 2>&1";
  RunResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) result.output.append(buffer, n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

inline nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream file(path);
  return nlohmann::json::parse(file);
}

/// TempDir()/name, removed; created again when `create`.
inline std::filesystem::path FreshDir(const std::string& name, bool create = false) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::remove_all(dir);
  if (create) std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace symfm6d::apps::testing_util
