#include "symfm6d/core/check.h"

#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cmath>

namespace symfm6d::core {
namespace {

TEST(Check, PassingCheckDoesNotThrow) { EXPECT_NO_THROW(SYMFM6D_CHECK(1 + 1 == 2, "math")); }

TEST(Check, FailingCheckThrowsWithMessageAndLocation) {
  const int value = 7;
  try {
    SYMFM6D_CHECK(value < 5, "value must be < 5, got ", value);
    FAIL() << "no throw";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("value must be < 5, got 7"), std::string::npos) << what;
    EXPECT_NE(what.find("check_test.cc:"), std::string::npos) << what;
  }
}

TEST(Check, EmptyMessageReportsCondition) {
  try {
    SYMFM6D_CHECK(2 < 1);
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("check failed: 2 < 1"), std::string::npos) << e.what();
  }
}

TEST(Check, FiniteChecksScalarsAndEigen) {
  EXPECT_NO_THROW(SYMFM6D_CHECK_FINITE(1.0, "x"));
  EXPECT_THROW(SYMFM6D_CHECK_FINITE(std::nan(""), "x"), Error);
  EXPECT_THROW(SYMFM6D_CHECK_FINITE(INFINITY, "x"), Error);
  Eigen::Vector3d v(1, 2, 3);
  EXPECT_NO_THROW(SYMFM6D_CHECK_FINITE(v, "v"));
  v(1) = std::nan("");
  try {
    SYMFM6D_CHECK_FINITE(v, "translation");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("translation contains NaN or Inf"), std::string::npos);
  }
}

TEST(Check, ThrowIsAnError) { EXPECT_THROW(SYMFM6D_THROW("bad ", 1), Error); }

}  // namespace
}  // namespace symfm6d::core
