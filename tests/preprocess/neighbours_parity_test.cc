// The pyramid indices against what the reference's data loader computed for the parity fixtures.
#include "symfm6d/preprocess/neighbours.h"
#include "symfm6d/tensor/tensor.h"

#include <gtest/gtest.h>

#include "tests/testing/parity_fixture.h"

namespace symfm6d::preprocess {
namespace {

Eigen::Matrix3Xf Cloud(const torch::Tensor& t) { return tensor::TensorToPoints(t.squeeze(0)); }

// Distance from each query to its j-th neighbour under `indices` ([M × k] flat).
std::vector<float> NeighbourDistances(const Eigen::Matrix3Xf& support,
                                      const Eigen::Matrix3Xf& queries,
                                      const std::vector<int64_t>& indices,
                                      int k) {
  std::vector<float> out(indices.size());
  for (size_t i = 0; i < indices.size(); ++i) {
    out[i] = (support.col(indices[i]) - queries.col(static_cast<Eigen::Index>(i / k))).norm();
  }
  return out;
}

std::vector<int64_t> Flat(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kInt64).contiguous();
  return std::vector<int64_t>(c.data_ptr<int64_t>(), c.data_ptr<int64_t>() + c.numel());
}

void CheckFixture(const std::string& name, bool stride) {
  const auto inputs = testing::LoadTensorDict(testing::ParityDir() + "/" + name + "/inputs.pt");
  PyramidOptions options;
  options.stride_sub_sampling = stride;
  const PointPyramid p = BuildPointPyramid(Cloud(inputs.at("cld_xyz0")), options);
  for (int i = 0; i < 4; ++i) {
    const std::string layer = std::to_string(i);
    const Eigen::Matrix3Xf ref_cloud = Cloud(inputs.at("cld_xyz" + layer));
    ASSERT_TRUE(p.xyz[i].isApprox(ref_cloud, 0)) << name << " layer " << i;
    // Neighbours may differ only among points at exactly the same distance (wrap-padded clouds
    // repeat points), so compare the distances of the k-th neighbours.
    const std::vector<int64_t> ref_nei = Flat(inputs.at("cld_nei_idx" + layer));
    EXPECT_EQ(NeighbourDistances(p.xyz[i], p.xyz[i], p.neighbours[i], 16),
              NeighbourDistances(p.xyz[i], p.xyz[i], ref_nei, 16))
        << name << " cld_nei_idx" << i;
    const std::vector<int64_t> ref_pool = Flat(inputs.at("cld_sub_idx" + layer));
    EXPECT_EQ(NeighbourDistances(p.xyz[i], p.Kept(i), p.pool[i], 16),
              NeighbourDistances(p.xyz[i], p.Kept(i), ref_pool, 16))
        << name << " cld_sub_idx" << i;
    const std::vector<int64_t> ref_up = Flat(inputs.at("cld_interp_idx" + layer));
    EXPECT_EQ(NeighbourDistances(p.Kept(i), p.xyz[i], p.upsample[i], 1),
              NeighbourDistances(p.Kept(i), p.xyz[i], ref_up, 1))
        << name << " cld_interp_idx" << i;
    size_t same = 0;
    for (size_t j = 0; j < ref_nei.size(); ++j) same += p.neighbours[i][j] == ref_nei[j];
    EXPECT_GT(static_cast<double>(same) / ref_nei.size(), 0.99) << name << " layer " << i;
  }
}

TEST(PointPyramidParity, SingleViewFixture) { CheckFixture("ffb6d_1view", false); }
TEST(PointPyramidParity, ThreeViewFixture) { CheckFixture("symfm6d_3view", true); }

}  // namespace
}  // namespace symfm6d::preprocess
