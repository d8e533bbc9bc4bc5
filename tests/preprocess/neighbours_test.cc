#include "symfm6d/preprocess/neighbours.h"

#include "symfm6d/core/check.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace symfm6d::preprocess {
namespace {

Eigen::Matrix3Xf RandomCloud(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  Eigen::Matrix3Xf cloud(3, n);
  for (int i = 0; i < cloud.size(); ++i) cloud.data()[i] = u(rng);
  return cloud;
}

// The k nearest by (squared distance, index): ties go to the lower index, as KdTree's do. The
// distance is summed in KdTree's order, so that both see the same ties.
std::vector<int64_t> BruteKnn(const Eigen::Matrix3Xf& support,
                              const Eigen::Matrix3Xf& queries,
                              int k) {
  std::vector<int64_t> out;
  for (Eigen::Index q = 0; q < queries.cols(); ++q) {
    std::vector<std::pair<float, int64_t>> ranked;
    for (Eigen::Index i = 0; i < support.cols(); ++i) {
      const Eigen::Vector3f d = queries.col(q) - support.col(i);
      ranked.emplace_back(d.x() * d.x() + d.y() * d.y() + d.z() * d.z(), i);
    }
    std::partial_sort(ranked.begin(), ranked.begin() + k, ranked.end());
    for (int j = 0; j < k; ++j) out.push_back(ranked[static_cast<size_t>(j)].second);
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

// Each search starts from the previous query's neighbours, so the visiting order changes every
// bound; the result must not change, not even among ties. A cloud of repeated points on a grid
// (wrap-padding and invalid pixels repeat points) has ties everywhere: they go to the lower index.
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
    const std::vector<int64_t> brute = BruteKnn(support, queries, k);
    EXPECT_EQ(tree.Knn(queries, k, KdTree::QueryOrder::kSpatial), brute) << "k = " << k;
    EXPECT_EQ(tree.Knn(queries, k, KdTree::QueryOrder::kAsGiven), brute) << "k = " << k;
    // One query at a time: no seeds at all.
    std::vector<int64_t> single;
    for (Eigen::Index q = 0; q < queries.cols(); ++q) {
      const std::vector<int64_t> one = tree.Knn(queries.col(q), k);
      single.insert(single.end(), one.begin(), one.end());
    }
    EXPECT_EQ(single, brute) << "k = " << k;
  }
  // The cloud searched for itself (in the tree's own order).
  EXPECT_EQ(tree.Knn(support, 16), BruteKnn(support, support, 16));
}

TEST(KdTree, NearestWithinIsStrictlyWithinTheBound) {
  const Eigen::Matrix3Xf support = RandomCloud(400, 7);
  const KdTree tree(support);
  const Eigen::Vector3f query(0.01f, -0.02f, 0.03f);
  const int64_t nearest = BruteKnn(support, query, 1)[0];
  const Eigen::Vector3f d = query - support.col(nearest);
  const float squared = d.x() * d.x() + d.y() * d.y() + d.z() * d.z();
  EXPECT_EQ(tree.NearestWithin(query, std::nextafter(squared, 1.0f)), nearest);
  EXPECT_EQ(tree.NearestWithin(query, squared), -1);
  EXPECT_EQ(tree.NearestWithin(query, 1e30f), nearest);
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
  // Up-sampling indices come from the neighbour lists (with a search for the rest): the same as a
  // plain search.
  for (int i = 0; i < 4; ++i) EXPECT_EQ(p.upsample[i], BruteKnn(p.Kept(i), p.xyz[i], 1)) << i;
}

// Wrap-padding repeats points: neighbours, pooling and up-sampling indices are then full of ties,
// which must go to the lower index exactly as a brute-force search sends them.
TEST(BuildPointPyramid, RepeatedPointsResolveTiesAsABruteForceSearch) {
  PyramidOptions options;
  options.stride_sub_sampling = true;
  const Eigen::Matrix3Xf distinct = RandomCloud(700, 8);
  Eigen::Matrix3Xf cloud(3, 1024);
  for (Eigen::Index i = 0; i < cloud.cols(); ++i) cloud.col(i) = distinct.col(i % 700);
  const PointPyramid p = BuildPointPyramid(cloud, options);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(p.neighbours[i], BruteKnn(p.xyz[i], p.xyz[i], 16)) << "layer " << i;
    EXPECT_EQ(p.upsample[i], BruteKnn(p.Kept(i), p.xyz[i], 1)) << "layer " << i;
  }
}

TEST(BuildPointPyramid, BadSizesAreErrors) {
  EXPECT_THROW(BuildPointPyramid(RandomCloud(1000, 5)), core::Error);  // Not a multiple of 256.
  PyramidOptions options;
  options.knn = 32;
  EXPECT_THROW(BuildPointPyramid(RandomCloud(512, 6), options),
               core::Error);  // Last layer: 2 points.
}

// SelfKnn must return exactly what the brute force (and KdTree) returns, ties included: on a
// volume, on surfaces of uneven density with isolated points far away (few, and many: the two
// last resorts), on repeated points, and on clouds of just k points.
TEST(SelfKnn, FindsExactlyTheNeighboursOfTheBruteForce) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  auto surfaces = [&](int n, int isolated) {
    Eigen::Matrix3Xf cloud(3, n);
    for (int i = 0; i < n; ++i) {
      const float x = unit(rng), y = unit(rng);
      // A slanted plane, dense on one side, and a box-like step in front of it.
      const float dense_x = x < 0.5f ? 0.25f * x : x;
      const float z = dense_x > 0.6f && y > 0.4f && y < 0.7f ? 0.5f : 0.8f + 0.2f * y;
      cloud.col(i) = Eigen::Vector3f(dense_x, y, z);
    }
    for (int i = 0; i < isolated; ++i) {
      cloud.col(i * 7 % n) =
          Eigen::Vector3f(20 * unit(rng) - 10, 20 * unit(rng) - 10, 10 * unit(rng));
    }
    for (int i = 0; i < n / 50; ++i) cloud.col(i * 13 % n) = cloud.col((i * 13 + 1) % n);
    return cloud;
  };
  std::vector<std::pair<std::string, Eigen::Matrix3Xf>> clouds = {
      {"volume", RandomCloud(3000, 22)},
      {"surfaces", surfaces(4000, 0)},
      {"surfaces, 20 isolated points", surfaces(4000, 20)},
      {"surfaces, 200 isolated points", surfaces(4000, 200)},
      {"16 points", RandomCloud(16, 23)},
      {"one point 40 times", Eigen::Matrix3Xf::Constant(3, 40, 0.3f)},
  };
  for (const auto& [what, cloud] : clouds) {
    const std::vector<int64_t> brute = BruteKnn(cloud, cloud, 16);
    EXPECT_EQ(SelfKnn(cloud, 16), brute) << what;
    EXPECT_EQ(KdTree(cloud).Knn(cloud, 16), brute) << what;
  }
  EXPECT_THROW(SelfKnn(RandomCloud(8, 24), 16), core::Error);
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

// A depth map of view `v`: a table plane with a box on it, holes, seen from a pose around the
// scene; the map is in view 0's frame, the camera attached.
XyzMap SceneMap(const Eigen::Matrix3f& map_from_cam, const Eigen::Vector3f& centre, uint32_t seed) {
  const double fx = 120, fy = 118, cx = 63.5, cy = 47.5;
  const int width = 128, height = 96;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  XyzMap map;
  map.width = width;
  map.height = height;
  map.camera = MapCamera{fx, fy, cx, cy, map_from_cam, centre};
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      float z = 0.8f + 0.3f * static_cast<float>(v) / height;  // A slanted plane.
      if (u > 40 && u < 70 && v > 30 && v < 60) z = 0.6f;      // A box: depth steps.
      z += 0.002f * unit(rng);       // Noise: a regular grid would tie its neighbours everywhere.
      if (unit(rng) < 0.05f) z = 0;  // Holes: the camera centre.
      const Eigen::Vector3f in_cam(static_cast<float>((u - cx) * z / fx),
                                   static_cast<float>((v - cy) * z / fy), z);
      const Eigen::Vector3f p = map_from_cam * in_cam + centre;
      map.xyz.insert(map.xyz.end(), {p.x(), p.y(), p.z()});
    }
  }
  return map;
}

// The image-window r2p search and the cell-grid p2r search must find what the k-d tree finds: the
// same distances for every r2p neighbour and the same p2r points, on maps with holes, depth steps
// and a second view seen through a rotation.
TEST(BuildFusionIndices, WindowSearchFindsTheSameNeighboursAsTheTree) {
  const Eigen::Matrix3f rotation =
      Eigen::AngleAxisf(0.4f, Eigen::Vector3f(0.2f, 1, 0.1f).normalized()).toRotationMatrix();
  std::vector<XyzMap> maps = {SceneMap(Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero(), 1),
                              SceneMap(rotation, Eigen::Vector3f(-0.3f, 0.05f, 0.1f), 2)};
  // Each view's points: distinct valid pixels of its own map, plus one repeated point (as
  // wrap-padding repeats them).
  const int per_view = 1024;
  Eigen::Matrix3Xf cloud(3, 2 * per_view);
  std::mt19937 rng(3);
  for (int v = 0; v < 2; ++v) {
    std::vector<int> valid;
    for (int p = 0; p < 128 * 96; ++p) {
      if (maps[v].xyz[3 * p + 2] != maps[v].camera->centre.z()) valid.push_back(p);
    }
    std::shuffle(valid.begin(), valid.end(), rng);
    for (int i = 0; i < per_view; ++i) {
      cloud.col(v * per_view + i) = Eigen::Map<const Eigen::Vector3f>(&maps[v].xyz[3 * valid[i]]);
    }
  }
  cloud.col(5) = cloud.col(6);
  // Ties for p2r: pairs of equal points in the stage cloud of layer 1 (every 4th point).
  for (int i = 0; i < 2 * per_view; i += 16) cloud.col(i + 8) = cloud.col(i);
  PyramidOptions options;
  options.stride_sub_sampling = true;
  const PointPyramid pyramid = BuildPointPyramid(cloud, options);
  FusionOptions fusion;
  fusion.decoder_strides = {4, 2, 1};
  const FusionIndices window = BuildFusionIndices(pyramid, maps, fusion);
  std::vector<XyzMap> plain = maps;
  for (XyzMap& map : plain) map.camera.reset();
  const FusionIndices tree = BuildFusionIndices(pyramid, plain, fusion);
  auto check = [&](const StageFusionIndices& a, const StageFusionIndices& b,
                   const Eigen::Matrix3Xf& stage, int stride, const std::string& what) {
    const Eigen::Index n = stage.cols() / 2;
    for (int v = 0; v < 2; ++v) {
      const Eigen::Matrix3Xf pixels = maps[v].Downsample(stride).Points();
      ASSERT_EQ(a.r2p[v].size(), b.r2p[v].size()) << what;
      size_t same = 0;
      for (size_t j = 0; j < a.r2p[v].size(); ++j) {
        const Eigen::Vector3f q = stage.col(v * n + static_cast<Eigen::Index>(j / 16));
        ASSERT_FLOAT_EQ((pixels.col(a.r2p[v][j]) - q).squaredNorm(),
                        (pixels.col(b.r2p[v][j]) - q).squaredNorm())
            << what << " view " << v << " entry " << j;
        same += a.r2p[v][j] == b.r2p[v][j];
      }
      EXPECT_GT(static_cast<double>(same) / a.r2p[v].size(), 0.99) << what;
      // p2r: both searches break ties towards the lower index.
      ASSERT_EQ(a.p2r[v].size(), static_cast<size_t>(pixels.cols())) << what;
      EXPECT_EQ(a.p2r[v], b.p2r[v]) << what << " view " << v;
    }
  };
  for (int i = 0; i < 4; ++i) {
    check(window.encoder[i], tree.encoder[i], pyramid.Kept(i), fusion.encoder_strides[i],
          "encoder " + std::to_string(i));
  }
  for (int j = 0; j < 3; ++j) {
    check(window.decoder[j], tree.decoder[j], pyramid.xyz[3 - j], fusion.decoder_strides[j],
          "decoder " + std::to_string(j));
  }
}

// p2r rules out the points that project outside the view's extended image (or lie behind it)
// by a bound instead of searching them for every pixel; where such a point is the nearest, the
// bound must not hide it. Points just beyond the planes through the extended image's borders, as
// near to a pixel as a point outside can be, points behind the camera and sparse points inside
// the image make each the nearest for some pixels.
TEST(BuildFusionIndices, PointsOutsideTheViewAreFoundWhereTheyAreNearest) {
  std::vector<XyzMap> maps = {SceneMap(Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero(), 4)};
  const MapCamera& cam = *maps[0].camera;
  const double margin = 0.25 * 128;  // The search grid's margin around the image, pixels.
  // The planes through the centre and the borders u = −margin, 128 + margin, v = −margin,
  // 96 + margin, as unit normals pointing into the extended frustum.
  const double left = (-margin - cam.cx) / cam.fx, right = (128 + margin - cam.cx) / cam.fx;
  const double top = (-margin - cam.cy) / cam.fy, bottom = (96 + margin - cam.cy) / cam.fy;
  const std::vector<Eigen::Vector3f> inward = {
      Eigen::Vector3f(1, 0, static_cast<float>(-left)).normalized(),
      Eigen::Vector3f(-1, 0, static_cast<float>(right)).normalized(),
      Eigen::Vector3f(0, 1, static_cast<float>(-top)).normalized(),
      Eigen::Vector3f(0, -1, static_cast<float>(bottom)).normalized()};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0, 1);
  auto at = [&](double u, double v, double z) {
    return Eigen::Vector3f(static_cast<float>((u - cam.cx) / cam.fx * z),
                           static_cast<float>((v - cam.cy) / cam.fy * z), static_cast<float>(z));
  };
  Eigen::Matrix3Xf cloud(3, 1024);
  for (int i = 0; i < 1024; ++i) {
    if (i < 40) {  // Just beyond a plane, 1 mm past the foot of a pixel's position.
      const int pixel = static_cast<int>(unit(rng) * 128 * 96);
      const Eigen::Vector3f x = Eigen::Map<const Eigen::Vector3f>(&maps[0].xyz[3 * pixel]);
      const Eigen::Vector3f& n = inward[static_cast<size_t>(i % 4)];
      cloud.col(i) = x - (n.dot(x) + 0.001f) * n;
    } else if (i < 48) {  // Behind the camera.
      cloud.col(i) = at(unit(rng) * 128, unit(rng) * 96, -0.2 - unit(rng));
    } else {  // Inside the image, sparse, behind the surface.
      cloud.col(i) = at(unit(rng) * 128, unit(rng) * 96, 0.9 + 2 * unit(rng));
    }
  }
  PyramidOptions options;
  options.num_layers = 1;  // The stage cloud is the first quarter: 48 outside, 208 inside.
  const PointPyramid pyramid = BuildPointPyramid(cloud, options);
  FusionOptions fusion;
  fusion.encoder_strides = {2};
  fusion.decoder_strides = {};
  const FusionIndices f = BuildFusionIndices(pyramid, maps, fusion);
  const Eigen::Matrix3Xf& stage = pyramid.Kept(0);
  const Eigen::Matrix3Xf pixels = maps[0].Downsample(2).Points();
  const std::vector<int64_t> brute = BruteKnn(stage, pixels, 1);
  ASSERT_EQ(f.encoder[0].p2r[0].size(), brute.size());
  int outside_nearest = 0;
  for (size_t j = 0; j < brute.size(); ++j) {
    const Eigen::Vector3f pixel = pixels.col(static_cast<Eigen::Index>(j));
    ASSERT_FLOAT_EQ((stage.col(f.encoder[0].p2r[0][j]) - pixel).squaredNorm(),
                    (stage.col(brute[j]) - pixel).squaredNorm())
        << "pixel " << j;
    outside_nearest += brute[j] < 48;
  }
  // The case the bound must get right occurs, and not only at a few pixels.
  EXPECT_GT(outside_nearest, 100);
  EXPECT_LT(outside_nearest, static_cast<int>(brute.size()) - 100);
}

// p2r breaks ties towards the lower index however the grid search visits the tied points: points
// on a plane at pixel positions that are exact in float (multiples of 1/64 m), so that many pixels
// are equally far from several of their nearest points, in different cells and lanes.
TEST(BuildFusionIndices, P2rTiesGoToTheLowerIndex) {
  const int width = 64, height = 48;
  XyzMap map;
  map.width = width;
  map.height = height;
  map.camera = MapCamera{64, 64, 32, 24, Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero()};
  auto at = [](int u, int v) { return Eigen::Vector3f((u - 32) / 64.f, (v - 24) / 64.f, 1.f); };
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3f p = at(u, v);
      map.xyz.insert(map.xyz.end(), {p.x(), p.y(), p.z()});
    }
  }
  std::vector<int> pixel_ids(width * height);
  std::iota(pixel_ids.begin(), pixel_ids.end(), 0);
  std::shuffle(pixel_ids.begin(), pixel_ids.end(), std::mt19937(11));
  Eigen::Matrix3Xf cloud(3, 1024);
  for (int i = 0; i < 1024; ++i) cloud.col(i) = at(pixel_ids[i] % width, pixel_ids[i] / width);
  PyramidOptions options;
  options.num_layers = 1;  // The stage cloud: the first 256 points.
  const PointPyramid pyramid = BuildPointPyramid(cloud, options);
  for (const int stride : {1, 2}) {
    FusionOptions fusion;
    fusion.encoder_strides = {stride};
    fusion.decoder_strides = {};
    const FusionIndices f = BuildFusionIndices(pyramid, {map}, fusion);
    const Eigen::Matrix3Xf pixels = map.Downsample(stride).Points();
    const std::vector<int64_t> brute = BruteKnn(pyramid.Kept(0), pixels, 1);
    int tied = 0;  // Pixels with more than one nearest point.
    for (Eigen::Index j = 0; j < pixels.cols(); ++j) {
      const float nearest =
          (pyramid.Kept(0).col(brute[static_cast<size_t>(j)]) - pixels.col(j)).squaredNorm();
      int count = 0;
      for (Eigen::Index i = 0; i < pyramid.Kept(0).cols(); ++i) {
        count += (pyramid.Kept(0).col(i) - pixels.col(j)).squaredNorm() == nearest;
      }
      tied += count > 1;
    }
    EXPECT_GT(tied, pixels.cols() / 10) << "stride " << stride;
    EXPECT_EQ(f.encoder[0].p2r[0], brute) << "stride " << stride;
  }
}

}  // namespace
}  // namespace symfm6d::preprocess
