#include "symfm6d/core/logging.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace symfm6d::core {
namespace {

TEST(ParseLogLevel, KnownAndUnknownNames) {
  EXPECT_EQ(ParseLogLevel("debug"), LogLevel::kDebug);
  EXPECT_EQ(ParseLogLevel("warning"), LogLevel::kWarning);
  EXPECT_EQ(ParseLogLevel("off"), LogLevel::kOff);
  EXPECT_THROW(ParseLogLevel("verbose"), Error);
}

TEST(AddLogFile, MessagesAtOrAboveLevelReachTheFile) {
  const std::string path = testing::TempDir() + "/symfm6d_logging_test.log";
  std::remove(path.c_str());
  AddLogFile(path);
  SetLogLevel(LogLevel::kInfo);
  SYMFM6D_LOG_INFO("hello {}", 42);
  SYMFM6D_LOG_DEBUG("hidden {}", 1);
  spdlog::default_logger()->flush();
  SetLogLevel(LogLevel::kWarning);
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  EXPECT_NE(text.str().find("hello 42"), std::string::npos) << text.str();
  EXPECT_EQ(text.str().find("hidden"), std::string::npos) << text.str();
}

}  // namespace
}  // namespace symfm6d::core
