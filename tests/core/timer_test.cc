#include "symfm6d/core/timer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

namespace symfm6d::core {
namespace {

TEST(Timer, MeasuresElapsedTime) {
  Timer timer;
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double ms = timer.ElapsedMilliseconds();
  EXPECT_GE(ms, 19.0);
  timer.Restart();
  EXPECT_LT(timer.ElapsedMilliseconds(), ms);
}

TEST(FormatDuration, HumanReadable) {
  EXPECT_EQ(FormatDuration(6.12), "6.1s");
  EXPECT_EQ(FormatDuration(245), "4m05s");
  EXPECT_EQ(FormatDuration(3723), "1h02m03s");
  EXPECT_EQ(FormatDuration(-1), "?");
  EXPECT_EQ(FormatDuration(NAN), "?");
}

}  // namespace
}  // namespace symfm6d::core
