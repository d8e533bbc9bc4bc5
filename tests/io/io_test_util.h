// Helpers shared by the io tests: a fresh folder per test under testing::TempDir(), writing
// small text files, and checking that a call throws core::Error with given message parts.
#pragma once

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace symfm6d::io::testing_util {

/// An empty folder unique to the running test: TempDir()/symfm6d_io/<suite>.<test>.
inline std::string TestDir() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "symfm6d_io" /
                                    (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

/// Writes `text` to `path`, creating parent folders.
inline void WriteText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream stream(path, std::ios::binary);
  stream << text;
  ASSERT_TRUE(stream.good()) << path;
}

/// Keeps the first `size` bytes of a file.
inline void Truncate(const std::string& path, size_t size) {
  std::filesystem::resize_file(path, size);
}

/// Expects `call` to throw core::Error whose message contains every one of `parts`.
inline void ExpectErrorWith(const std::function<void()>& call,
                            const std::vector<std::string>& parts) {
  try {
    call();
    ADD_FAILURE() << "expected core::Error containing '" << (parts.empty() ? "" : parts[0]) << "'";
  } catch (const core::Error& error) {
    const std::string message = error.what();
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos)
          << "message '" << message << "' lacks '" << part << "'";
    }
  }
}

}  // namespace symfm6d::io::testing_util
