// Test main: seeds every RNG before each test so that tests are independent of their order, and
// keeps the log quiet unless SYMFM6D_TEST_LOG is set.
#include "symfm6d/core/logging.h"
#include "symfm6d/core/random.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace {

class SeedEveryTest : public testing::EmptyTestEventListener {
  void OnTestStart(const testing::TestInfo&) override { symfm6d::core::SeedEverything(0); }
};

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  const char* log = std::getenv("SYMFM6D_TEST_LOG");
  symfm6d::core::SetLogLevel(log != nullptr ? symfm6d::core::ParseLogLevel(log)
                                            : symfm6d::core::LogLevel::kWarning);
  testing::UnitTest::GetInstance()->listeners().Append(new SeedEveryTest);
  return RUN_ALL_TESTS();
}
