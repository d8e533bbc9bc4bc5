#include "symfm6d/tensor/tensor.h"

#include "symfm6d/core/random.h"

#include <gtest/gtest.h>

namespace symfm6d::tensor {
namespace {

TEST(CheckShape, AcceptsMatchingAndWildcardSizes) {
  const torch::Tensor t = torch::zeros({2, 5, 3});
  EXPECT_NO_THROW(SYMFM6D_CHECK_SHAPE(t, {2, 5, 3}));
  EXPECT_NO_THROW(SYMFM6D_CHECK_SHAPE(t, {-1, -1, 3}));
  EXPECT_TRUE(ShapeMatches(t, {2, -1, 3}));
  EXPECT_FALSE(ShapeMatches(t, {2, 5}));
}

TEST(CheckShape, MessageNamesExpressionAndBothShapes) {
  const torch::Tensor points = torch::zeros({2, 5});
  try {
    SYMFM6D_CHECK_SHAPE(points, {-1, 3});
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("points"), std::string::npos) << what;
    EXPECT_NE(what.find("[-1, 3]"), std::string::npos) << what;
    EXPECT_NE(what.find("[2, 5]"), std::string::npos) << what;
  }
}

TEST(ParseDevice, CpuAndErrors) {
  EXPECT_EQ(ParseDevice("cpu"), torch::Device(torch::kCPU));
  EXPECT_THROW(ParseDevice("gpu"), core::Error);
  if (!torch::cuda::is_available()) {
    try {
      ParseDevice("cuda");
      FAIL() << "no throw without CUDA";
    } catch (const core::Error& e) {
      EXPECT_NE(std::string(e.what()).find("CUDA is not available"), std::string::npos);
    }
  }
}

TEST(ParseDevice, Cuda_CUDA) {
  if (!torch::cuda::is_available()) GTEST_SKIP() << "no CUDA device";
  EXPECT_TRUE(ParseDevice("cuda").is_cuda());
  EXPECT_TRUE(ParseDevice("cuda:0").is_cuda());
}

TEST(SeedEverything, MakesTorchAndCoreRepeatable) {
  SeedEverything(42);
  const torch::Tensor a = torch::rand({8});
  const uint64_t ra = core::GlobalRng()();
  SeedEverything(42);
  const torch::Tensor b = torch::rand({8});
  EXPECT_TRUE(torch::equal(a, b));
  EXPECT_EQ(ra, core::GlobalRng()());
  SeedEverything(43);
  EXPECT_FALSE(torch::equal(a, torch::rand({8})));
}

TEST(PointsToTensor, RoundTripKeepsLayout) {
  Eigen::Matrix3Xf points(3, 2);
  points << 1, 4, 2, 5, 3, 6;
  const torch::Tensor t = PointsToTensor(points);
  ASSERT_EQ(t.size(0), 2);
  EXPECT_FLOAT_EQ(t[0][0].item<float>(), 1.f);
  EXPECT_FLOAT_EQ(t[0][2].item<float>(), 3.f);
  EXPECT_FLOAT_EQ(t[1][1].item<float>(), 5.f);
  EXPECT_TRUE(TensorToPoints(t).isApprox(points));
  EXPECT_THROW(TensorToPoints(torch::zeros({4})), core::Error);
}

}  // namespace
}  // namespace symfm6d::tensor
