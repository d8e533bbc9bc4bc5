#include "symfm6d/core/progress.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

namespace symfm6d::core {
namespace {

TEST(FormatProgressLine, HalfwayShowsBarRateAndEta) {
  const std::string line = FormatProgressLine("train", "it", 50, 100, 10.0, 10, "loss 0.5");
  EXPECT_EQ(line, "train [#####-----]  50% 50/100  5.00 it/s  ETA 10.0s  loss 0.5");
}

TEST(FormatProgressLine, FinishedShowsTotalTime) {
  const std::string line = FormatProgressLine("gen", "scene", 200, 200, 125.0, 4, "");
  EXPECT_EQ(line, "gen [####] 100% 200/200  1.60 scene/s  took 2m05s");
}

TEST(FormatProgressLine, NothingDoneHasUnknownEta) {
  const std::string line = FormatProgressLine("x", "it", 0, 10, 0.0, 0, "");
  EXPECT_EQ(line, "x   0% 0/10  - it/s  ETA ?");
}

TEST(ProgressBar, CountsUpdatesAndClampsAtTotal) {
  ProgressOptions options;
  options.enabled = false;
  ProgressBar bar(3, "t", "it", options);
  bar.Update();
  bar.Update(5);
  EXPECT_EQ(bar.done(), 3);
  bar.Finish();
}

TEST(ProgressOptions, InvalidOptionsThrowNamingTheField) {
  ProgressOptions options;
  options.bar_width = -1;
  try {
    options.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bar_width"), std::string::npos);
  }
  EXPECT_THROW(ProgressBar(-1, "t"), Error);
}

}  // namespace
}  // namespace symfm6d::core
