// The one logging header of symfm6d. Nothing else includes spdlog.
//
// Levels and what they mean here:
//   error   something failed and the program throws or exits non-zero right after
//   warning something is wrong but recoverable (a sample skipped, a retry, a fallback used)
//   info    what a user wants to see while a job runs (progress, results, files written)
//   debug   details for developers (sizes, timings of sub-steps); off unless --verbose
#pragma once

#include <spdlog/spdlog.h>

#include <string>

namespace symfm6d::core {

enum class LogLevel { kDebug, kInfo, kWarning, kError, kOff };

/// Sets the level of the process-wide logger (default: kInfo).
void SetLogLevel(LogLevel level);
/// Parses "debug", "info", "warning", "error", "off"; throws symfm6d::core::Error otherwise.
LogLevel ParseLogLevel(const std::string& name);
/// Also writes every message to `path` (appending). Used by apps for the run directory's log.
void AddLogFile(const std::string& path);

}  // namespace symfm6d::core

#define SYMFM6D_LOG_DEBUG(...) SPDLOG_DEBUG(__VA_ARGS__)
#define SYMFM6D_LOG_INFO(...) SPDLOG_INFO(__VA_ARGS__)
#define SYMFM6D_LOG_WARNING(...) SPDLOG_WARN(__VA_ARGS__)
#define SYMFM6D_LOG_ERROR(...) SPDLOG_ERROR(__VA_ARGS__)
