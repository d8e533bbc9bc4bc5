#include "symfm6d/core/text.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>

namespace symfm6d::core {
namespace {

TEST(EditDistance, CountsInsertionsDeletionsAndSubstitutions) {
  EXPECT_EQ(EditDistance("", ""), 0u);
  EXPECT_EQ(EditDistance("abc", ""), 3u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("epochs", "epoch"), 1u);
}

TEST(NearestKey, PicksTheClosestValidKey) {
  const std::vector<std::string> valid = {"train.lr", "train.epochs", "data.num_views"};
  EXPECT_EQ(NearestKey("train.epoch", valid), "train.epochs");
  EXPECT_EQ(NearestKey("data.num_view", valid), "data.num_views");
  EXPECT_EQ(NearestKey("train.rl", valid), "train.lr");
  EXPECT_THROW(NearestKey("x", {}), Error);
}

TEST(SplitList, TrimsAndDropsEmptyParts) {
  EXPECT_EQ(SplitList("1, 2 ,3"), (std::vector<std::string>{"1", "2", "3"}));
  EXPECT_EQ(SplitList(""), std::vector<std::string>{});
  EXPECT_EQ(SplitList("a,,b,"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(SplitList("x=1;y=2", ';'), (std::vector<std::string>{"x=1", "y=2"}));
}

TEST(Lossless, ShortestDecimalThatReadsBack) {
  EXPECT_EQ(Lossless(0.1), "0.1");
  EXPECT_EQ(Lossless(-3.0), "-3");
  const double x = 0.0123456789012345678;
  EXPECT_EQ(std::strtod(Lossless(x).c_str(), nullptr), x);
  EXPECT_EQ(Lossless(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(Lossless(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(Lossless(-std::nan("")), "nan");
}

TEST(FormatInt, FillsTheNumberOfDatasetNames) {
  EXPECT_EQ(FormatInt("frame%04d.jpg", 7), "frame0007.jpg");
  EXPECT_EQ(FormatInt("sequence%09d", 123456), "sequence000123456");
  EXPECT_EQ(FormatInt("%06d", -3), "-00003");
}

}  // namespace
}  // namespace symfm6d::core
