#include "symfm6d/core/logging.h"

#include "symfm6d/core/check.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <mutex>

namespace symfm6d::core {
namespace {

std::shared_ptr<spdlog::logger> MakeDefaultLogger() {
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto logger = std::make_shared<spdlog::logger>("symfm6d", sink);
  logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  logger->set_level(spdlog::level::info);
  return logger;
}

std::once_flag g_init_once;

void EnsureLogger() {
  std::call_once(g_init_once, [] { spdlog::set_default_logger(MakeDefaultLogger()); });
}

spdlog::level::level_enum ToSpd(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return spdlog::level::debug;
    case LogLevel::kInfo:
      return spdlog::level::info;
    case LogLevel::kWarning:
      return spdlog::level::warn;
    case LogLevel::kError:
      return spdlog::level::err;
    case LogLevel::kOff:
      return spdlog::level::off;
  }
  return spdlog::level::info;
}

// Installs the symfm6d logger before main() so that the first message has our format.
const bool g_logger_installed = (EnsureLogger(), true);

}  // namespace

void SetLogLevel(LogLevel level) {
  EnsureLogger();
  spdlog::set_level(ToSpd(level));
}

LogLevel ParseLogLevel(const std::string& name) {
  if (name == "debug") return LogLevel::kDebug;
  if (name == "info") return LogLevel::kInfo;
  if (name == "warning" || name == "warn") return LogLevel::kWarning;
  if (name == "error") return LogLevel::kError;
  if (name == "off") return LogLevel::kOff;
  SYMFM6D_THROW("unknown log level '", name, "' (expected debug, info, warning, error or off)");
}

void AddLogFile(const std::string& path) {
  EnsureLogger();
  auto sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(path, /*truncate=*/false);
  sink->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] %v");
  spdlog::default_logger()->sinks().push_back(sink);
}

}  // namespace symfm6d::core
