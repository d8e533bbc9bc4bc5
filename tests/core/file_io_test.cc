#include "symfm6d/core/file_io.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace symfm6d::core {
namespace {

namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

TEST(WriteFileAtomic, WritesAndLeavesNoTemporary) {
  const std::string path = ::testing::TempDir() + "/symfm6d_atomic.txt";
  WriteFileAtomic(path, "first");
  WriteFileAtomic(path, "second");
  EXPECT_EQ(Read(path), "second");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(WriteFileAtomic, AFailureNamesTheFileAndKeepsTheOldContent) {
  const std::string dir = ::testing::TempDir() + "/symfm6d_atomic_dir";
  fs::remove_all(dir);
  fs::create_directories(dir + "/out.txt.tmp");  // The temporary file cannot be opened.
  std::ofstream(dir + "/out.txt") << "old";
  try {
    WriteFileAtomic(dir + "/out.txt", "new");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("out.txt: cannot open"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Read(dir + "/out.txt"), "old");
  EXPECT_THROW(WriteFileAtomic(dir + "/missing/folder/x.txt", "x"), Error);
}

}  // namespace
}  // namespace symfm6d::core
