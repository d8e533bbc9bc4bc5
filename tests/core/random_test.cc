#include "symfm6d/core/random.h"

#include <gtest/gtest.h>

#include <set>

namespace symfm6d::core {
namespace {

TEST(SeedEverything, SameSeedSameSequence) {
  SeedEverything(123);
  const uint64_t a = GlobalRng()(), b = GlobalRng()();
  EXPECT_EQ(CurrentSeed(), 123u);
  SeedEverything(123);
  EXPECT_EQ(GlobalRng()(), a);
  EXPECT_EQ(GlobalRng()(), b);
  SeedEverything(124);
  EXPECT_NE(GlobalRng()(), a);
}

TEST(DeriveSeed, DistinctStreamsAndDeterministic) {
  std::set<uint64_t> seeds;
  for (uint64_t s = 0; s < 1000; ++s) seeds.insert(DeriveSeed(7, s));
  EXPECT_EQ(seeds.size(), 1000u);
  EXPECT_EQ(DeriveSeed(7, 3), DeriveSeed(7, 3));
  EXPECT_NE(DeriveSeed(7, 3), DeriveSeed(8, 3));
}

}  // namespace
}  // namespace symfm6d::core
