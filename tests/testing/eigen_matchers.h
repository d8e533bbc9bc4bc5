// Test helpers for Eigen values: EXPECT_THAT(a, EigenNear(b, 1e-9)) prints both and the max error.
#pragma once

#include <Eigen/Core>
#include <gmock/gmock.h>

namespace symfm6d::testing {

MATCHER_P2(EigenNear, expected, tolerance, "") {
  if (arg.rows() != expected.rows() || arg.cols() != expected.cols()) {
    *result_listener << "shape " << arg.rows() << "x" << arg.cols() << " vs " << expected.rows()
                     << "x" << expected.cols();
    return false;
  }
  const double error = (arg - expected).cwiseAbs().maxCoeff();
  *result_listener << "max abs error " << error << "\nactual:\n"
                   << arg << "\nexpected:\n"
                   << expected;
  return error <= tolerance;
}

}  // namespace symfm6d::testing
