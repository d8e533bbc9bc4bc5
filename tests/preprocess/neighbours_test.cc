#include "symfm6d/preprocess/neighbours.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

namespace symfm6d::preprocess {
namespace {

Eigen::Matrix3Xf RandomCloud(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  Eigen::Matrix3Xf cloud(3, n);
  for (int i = 0; i < cloud.size(); ++i) cloud.data()[i] = u(rng);
  return cloud;
}

std::vector<int64_t> BruteKnn(const Eigen::Matrix3Xf& support,
                              const Eigen::Matrix3Xf& queries,
                              int k) {
  std::vector<int64_t> out;
  for (Eigen::Index q = 0; q < queries.cols(); ++q) {
    std::vector<int64_t> idx(support.cols());
    std::iota(idx.begin(), idx.end(), 0);
    const Eigen::VectorXf d = (support.colwise() - queries.col(q)).colwise().squaredNorm();
    std::partial_sort(idx.begin(), idx.begin() + k, idx.end(),
                      [&](int64_t a, int64_t b) { return d(a) < d(b); });
    out.insert(out.end(), idx.begin(), idx.begin() + k);
  }
  return out;
}

TEST(KdTree, KnnEqualsBruteForce) {
  const Eigen::Matrix3Xf support = RandomCloud(500, 1), queries = RandomCloud(60, 2);
  EXPECT_EQ(KnnSearch(support, queries, 16), BruteKnn(support, queries, 16));
  EXPECT_EQ(KnnSearch(support, support, 1), BruteKnn(support, support, 1));
  EXPECT_THROW(KnnSearch(support, queries, 501), core::Error);
  EXPECT_THROW(KnnSearch(Eigen::Matrix3Xf(3, 0), queries, 1), core::Error);
}

// Each search starts from a bound derived from the previous query, so the visiting order changes
// every bound; the result must not change, not even among ties. A cloud of repeated points on a
// grid (wrap-padding and invalid pixels repeat points) has ties everywhere.
TEST(KdTree, KnnIsTheSameInEveryQueryOrderIncludingTies) {
  Eigen::Matrix3Xf support(3, 3000);
  for (int i = 0; i < 3000; ++i) {
    const int cell = (i * 7) % 1000;  // Every grid point three times.
    support.col(i) = Eigen::Vector3f(cell % 10, (cell / 10) % 10, cell / 100) * 0.01f;
  }
  Eigen::Matrix3Xf queries(3, 1200);
  queries.leftCols(1000) = RandomCloud(1000, 3).array() * 0.25f + 0.05f;
  queries.rightCols(200) = support.leftCols(200);  // Queries on points, exact ties.
  const KdTree tree(support);
  for (const int k : {1, 16}) {
    const std::vector<int64_t> spatial = tree.Knn(queries, k, KdTree::QueryOrder::kSpatial);
    const std::vector<int64_t> given = tree.Knn(queries, k, KdTree::QueryOrder::kAsGiven);
    EXPECT_EQ(spatial, given) << "k = " << k;
    // One query at a time: no bound at all.
    std::vector<int64_t> single;
    for (Eigen::Index q = 0; q < queries.cols(); ++q) {
      const std::vector<int64_t> one = tree.Knn(queries.col(q), k);
      single.insert(single.end(), one.begin(), one.end());
    }
    EXPECT_EQ(spatial, single) << "k = " << k;
    // And the distances are the true k smallest.
    const std::vector<int64_t> brute = BruteKnn(support, queries, k);
    for (size_t i = 0; i < brute.size(); ++i) {
      const Eigen::Index q = static_cast<Eigen::Index>(i / k);
      ASSERT_FLOAT_EQ((support.col(spatial[i]) - queries.col(q)).squaredNorm(),
                      (support.col(brute[i]) - queries.col(q)).squaredNorm())
          << "query " << q << " neighbour " << i % k;
    }
  }
}

TEST(BuildPointPyramid, SingleViewKeepsTheFirstQuarter) {
  const Eigen::Matrix3Xf cloud = RandomCloud(1024, 3);
  const PointPyramid p = BuildPointPyramid(cloud);
  ASSERT_EQ(p.xyz.size(), 4u);
  const int sizes[4] = {1024, 256, 64, 16};
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(p.xyz[i].cols(), sizes[i]);
    EXPECT_EQ(p.neighbours[i], BruteKnn(p.xyz[i], p.xyz[i], 16)) << "layer " << i;
    const Eigen::Matrix3Xf& kept = p.Kept(i);
    ASSERT_EQ(kept.cols(), sizes[i] / 4);
    EXPECT_TRUE(kept.isApprox(p.xyz[i].leftCols(sizes[i] / 4)));
    EXPECT_EQ(p.pool[i], std::vector<int64_t>(p.neighbours[i].begin(),
                                              p.neighbours[i].begin() + sizes[i] / 4 * 16));
    EXPECT_EQ(p.upsample[i], BruteKnn(kept, p.xyz[i], 1));
  }
  EXPECT_EQ(p.last_sub.cols(), 4);
}

TEST(BuildPointPyramid, StrideSubSamplingKeepsEveryFourthPoint) {
  PyramidOptions options;
  options.stride_sub_sampling = true;
  const Eigen::Matrix3Xf cloud = RandomCloud(3 * 512, 4);
  const PointPyramid p = BuildPointPyramid(cloud, options);
  for (Eigen::Index j = 0; j < p.xyz[1].cols(); ++j) EXPECT_EQ(p.xyz[1].col(j), cloud.col(4 * j));
  EXPECT_EQ(p.pool[0][16 * 5 + 3], p.neighbours[0][16 * 20 + 3]);
}

TEST(BuildPointPyramid, BadSizesAreErrors) {
  EXPECT_THROW(BuildPointPyramid(RandomCloud(1000, 5)), core::Error);  // Not a multiple of 256.
  PyramidOptions options;
  options.knn = 32;
  EXPECT_THROW(BuildPointPyramid(RandomCloud(512, 6), options),
               core::Error);  // Last layer: 2 points.
}

TEST(XyzMap, DownsamplePicksTheTopLeftPixelOfEachBlock) {
  XyzMap map;
  map.width = 4;
  map.height = 4;
  for (int i = 0; i < 16; ++i) map.xyz.insert(map.xyz.end(), {float(i), 0.f, 1.f});
  const XyzMap half = map.Downsample(2);
  ASSERT_EQ(half.width, 2);
  ASSERT_EQ(half.height, 2);
  EXPECT_EQ(half.xyz[0], 0.f);
  EXPECT_EQ(half.xyz[3], 2.f);
  EXPECT_EQ(half.xyz[6], 8.f);
  EXPECT_EQ(half.xyz[9], 10.f);
}

XyzMap RandomMap(int width, int height, uint32_t seed) {
  XyzMap map;
  map.width = width;
  map.height = height;
  const Eigen::Matrix3Xf points = RandomCloud(width * height, seed);
  map.xyz.assign(points.data(), points.data() + points.size());
  return map;
}

TEST(BuildFusionIndices, EachViewGathersFromItsOwnMapAndScattersFromTheFusedCloud) {
  PyramidOptions options;
  options.stride_sub_sampling = true;
  const Eigen::Matrix3Xf cloud = RandomCloud(2 * 512, 7);
  const PointPyramid p = BuildPointPyramid(cloud, options);
  const std::vector<XyzMap> maps = {RandomMap(64, 48, 8), RandomMap(64, 48, 9)};
  const FusionIndices f = BuildFusionIndices(p, maps);
  ASSERT_EQ(f.encoder.size(), 4u);
  ASSERT_EQ(f.decoder.size(), 3u);
  for (int v = 0; v < 2; ++v) {
    // Encoder stage 1: image stride 8, the kept points of layer 1 (64 points, 32 per view).
    const Eigen::Matrix3Xf pixels = maps[v].Downsample(8).Points();
    const Eigen::Matrix3Xf& kept = p.Kept(1);
    EXPECT_EQ(f.encoder[1].r2p[v], BruteKnn(pixels, kept.middleCols(v * 32, 32), 16))
        << "view " << v;
    EXPECT_EQ(f.encoder[1].p2r[v], BruteKnn(kept, pixels, 1)) << "view " << v;
    // Decoder stage 2: image stride 2, cld_xyz1 (256 points, 128 per view).
    const Eigen::Matrix3Xf fine = maps[v].Downsample(2).Points();
    EXPECT_EQ(f.decoder[2].p2r[v], BruteKnn(p.xyz[1], fine, 1));
    EXPECT_EQ(f.decoder[2].r2p[v].size(), 128u * 16u);
  }
  std::vector<XyzMap> mismatched = {RandomMap(64, 48, 8), RandomMap(32, 48, 9)};
  EXPECT_THROW(BuildFusionIndices(p, mismatched), core::Error);
}

}  // namespace
}  // namespace symfm6d::preprocess
