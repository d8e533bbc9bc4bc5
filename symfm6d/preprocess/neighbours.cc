#include "symfm6d/preprocess/neighbours.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/kdtree.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace symfm6d::preprocess {
namespace {

using CloudAdaptor = geometry::PointColumnsAdaptor<float>;
using Tree = geometry::KdTree3<float>;

}  // namespace

struct KdTree::Impl {
  CloudAdaptor adaptor;
  Tree tree;
  explicit Impl(const Eigen::Matrix3Xf* points)
      // Leaves of up to 24 points: measured 10 % faster than 10 for the 16-NN and 1-NN searches of
      // a full-size sample.
      : adaptor{points}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(24)) {
    tree.buildIndex();
  }
};

KdTree::KdTree(const Eigen::Matrix3Xf& points) {
  SYMFM6D_CHECK(points.cols() >= 1, "KdTree: empty cloud");
  SYMFM6D_CHECK_FINITE(points, "KdTree: points");
  impl_ = std::make_unique<Impl>(&points);
}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

int64_t KdTree::size() const { return impl_->adaptor.points->cols(); }

namespace {

// Spreads the low 21 bits of x to every third bit.
uint64_t SpreadBits(uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

// The queries' indices sorted along a Morton (Z-order) curve over their bounding box.
std::vector<uint32_t> MortonOrder(const Eigen::Matrix3Xf& points) {
  const Eigen::Vector3f low = points.rowwise().minCoeff();
  const Eigen::Vector3f extent = (points.rowwise().maxCoeff() - low).cwiseMax(1e-12f);
  const Eigen::Vector3f scale = Eigen::Vector3f::Constant(2097151.0f).cwiseQuotient(extent);
  std::vector<std::pair<uint64_t, uint32_t>> keyed(static_cast<size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3f cell = (points.col(i) - low).cwiseProduct(scale);
    keyed[static_cast<size_t>(i)] = {SpreadBits(static_cast<uint64_t>(cell.x())) |
                                         SpreadBits(static_cast<uint64_t>(cell.y())) << 1 |
                                         SpreadBits(static_cast<uint64_t>(cell.z())) << 2,
                                     static_cast<uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<uint32_t> order(keyed.size());
  for (size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
  return order;
}

}  // namespace

std::vector<int64_t> KdTree::Knn(const Eigen::Matrix3Xf& queries, int k, QueryOrder order) const {
  SYMFM6D_CHECK(k >= 1 && k <= size(), "Knn: k = ", k, " but the cloud has ", size(), " points");
  SYMFM6D_CHECK_FINITE(queries, "Knn: queries");
  const size_t m = static_cast<size_t>(queries.cols());
  std::vector<int64_t> out(m * static_cast<size_t>(k));
  std::vector<uint32_t> visit;
  if (order == QueryOrder::kSpatial) visit = MortonOrder(queries);
  std::vector<uint32_t> indices(k);
  std::vector<float> distances(k);
  const nanoflann::SearchParams params;
  // The previous query and the distance of its k-th neighbour: every one of its k neighbours
  // lies within |q − previous| + that distance of q, so q's k-th neighbour does too. A search
  // started with that (slightly widened) bound visits the same leaves in the same order as a
  // plain one, less the branches farther than the bound, and so finds the same points in the
  // same order; should rounding make the bound too tight (fewer than k found), the query is
  // searched again without one.
  Eigen::Vector3f previous = Eigen::Vector3f::Zero();
  float previous_kth = -1;
  for (size_t step = 0; step < m; ++step) {
    const Eigen::Index q =
        visit.empty() ? static_cast<Eigen::Index>(step) : static_cast<Eigen::Index>(visit[step]);
    const Eigen::Vector3f query = queries.col(q);
    nanoflann::KNNResultSet<float, uint32_t> result(k);
    result.init(indices.data(), distances.data());
    if (previous_kth >= 0) {
      const float reach = (query - previous).norm() + previous_kth;
      distances[k - 1] = reach * reach * 1.0001f + 1e-12f;
    }
    impl_->tree.findNeighbors(result, query.data(), params);
    if (!result.full()) {
      result.init(indices.data(), distances.data());
      impl_->tree.findNeighbors(result, query.data(), params);
    }
    for (int j = 0; j < k; ++j) out[static_cast<size_t>(q) * k + j] = indices[j];
    previous = query;
    previous_kth = std::sqrt(distances[k - 1]);
  }
  return out;
}

std::vector<int64_t> KnnSearch(const Eigen::Matrix3Xf& support,
                               const Eigen::Matrix3Xf& queries,
                               int k) {
  return KdTree(support).Knn(queries, k);
}

void PyramidOptions::Check() const {
  SYMFM6D_CHECK(num_layers >= 1, "PyramidOptions.num_layers must be >= 1");
  SYMFM6D_CHECK(sub_sampling >= 1, "PyramidOptions.sub_sampling must be >= 1");
  SYMFM6D_CHECK(knn >= 1, "PyramidOptions.knn must be >= 1");
}

const Eigen::Matrix3Xf& PointPyramid::Kept(int layer) const {
  SYMFM6D_CHECK(layer >= 0 && layer < static_cast<int>(xyz.size()), "PointPyramid: no layer ",
                layer);
  return layer + 1 < static_cast<int>(xyz.size()) ? xyz[layer + 1] : last_sub;
}

PointPyramid BuildPointPyramid(const Eigen::Matrix3Xf& cloud, const PyramidOptions& options) {
  options.Check();
  SYMFM6D_CHECK_FINITE(cloud, "BuildPointPyramid: cloud");
  int64_t divisor = 1;
  for (int i = 0; i < options.num_layers; ++i) divisor *= options.sub_sampling;
  SYMFM6D_CHECK(cloud.cols() % divisor == 0, "BuildPointPyramid: ", cloud.cols(),
                " points are not a multiple of ", divisor, " (sub_sampling^num_layers)");
  PointPyramid pyramid;
  Eigen::Matrix3Xf current = cloud;
  for (int layer = 0; layer < options.num_layers; ++layer) {
    const Eigen::Index n = current.cols(), kept = n / options.sub_sampling;
    SYMFM6D_CHECK(n >= options.knn, "BuildPointPyramid: layer ", layer, " has ", n,
                  " points, fewer than knn = ", options.knn);
    const KdTree tree(current);
    std::vector<int64_t> neighbours = tree.Knn(current, options.knn);
    Eigen::Matrix3Xf sub(3, kept);
    std::vector<int64_t> pool(static_cast<size_t>(kept) * options.knn);
    for (Eigen::Index j = 0; j < kept; ++j) {
      const Eigen::Index source = options.stride_sub_sampling ? j * options.sub_sampling : j;
      sub.col(j) = current.col(source);
      std::copy_n(neighbours.begin() + source * options.knn, options.knn,
                  pool.begin() + j * options.knn);
    }
    pyramid.upsample.push_back(KnnSearch(sub, current, 1));
    pyramid.xyz.push_back(current);
    pyramid.neighbours.push_back(std::move(neighbours));
    pyramid.pool.push_back(std::move(pool));
    current = std::move(sub);
  }
  pyramid.last_sub = std::move(current);
  return pyramid;
}

XyzMap XyzMap::Downsample(int stride) const {
  SYMFM6D_CHECK(stride >= 1, "XyzMap::Downsample: stride must be >= 1");
  SYMFM6D_CHECK(xyz.size() == static_cast<size_t>(width) * height * 3, "XyzMap: ", xyz.size(),
                " values for ", width, "x", height);
  XyzMap out;
  out.width = (width + stride - 1) / stride;
  out.height = (height + stride - 1) / stride;
  out.xyz.resize(static_cast<size_t>(out.width) * out.height * 3);
  for (int r = 0; r < out.height; ++r) {
    for (int c = 0; c < out.width; ++c) {
      const float* src = &xyz[(static_cast<size_t>(r) * stride * width + c * stride) * 3];
      std::copy_n(src, 3, &out.xyz[(static_cast<size_t>(r) * out.width + c) * 3]);
    }
  }
  return out;
}

Eigen::Matrix3Xf XyzMap::Points() const {
  return Eigen::Map<const Eigen::Matrix3Xf>(xyz.data(), 3,
                                            static_cast<Eigen::Index>(width) * height);
}

void FusionOptions::Check(int num_layers) const {
  SYMFM6D_CHECK(pixels_per_point >= 1, "FusionOptions.pixels_per_point must be >= 1");
  SYMFM6D_CHECK(static_cast<int>(encoder_strides.size()) == num_layers,
                "FusionOptions: ", encoder_strides.size(), " encoder strides for ", num_layers,
                " layers");
  SYMFM6D_CHECK(static_cast<int>(decoder_strides.size()) <= num_layers - 1,
                "FusionOptions: more decoder strides than decoder stages");
}

namespace {

// The stride-s pixel clouds and their trees of every view, built once per stride.
class PixelTrees {
 public:
  explicit PixelTrees(const std::vector<XyzMap>& maps) : maps_(maps) {}
  struct Entry {
    Eigen::Matrix3Xf pixels;
    std::unique_ptr<KdTree> tree;
  };
  const Entry& Get(size_t view, int stride) {
    auto& slot = cache_[{view, stride}];
    if (!slot) {
      slot = std::make_unique<Entry>();
      slot->pixels = maps_[view].Downsample(stride).Points();
      slot->tree = std::make_unique<KdTree>(slot->pixels);
    }
    return *slot;
  }

 private:
  const std::vector<XyzMap>& maps_;
  std::map<std::pair<size_t, int>, std::unique_ptr<Entry>> cache_;
};

// r2p and p2r of one stage: `cloud` is the view-major stage cloud.
StageFusionIndices StageIndices(const Eigen::Matrix3Xf& cloud,
                                PixelTrees* trees,
                                size_t views,
                                int stride,
                                int pixels_per_point) {
  SYMFM6D_CHECK(cloud.cols() % static_cast<Eigen::Index>(views) == 0,
                "BuildFusionIndices: ", cloud.cols(), " stage points for ", views, " views");
  const Eigen::Index per_view = cloud.cols() / static_cast<Eigen::Index>(views);
  const KdTree cloud_tree(cloud);
  StageFusionIndices out;
  for (size_t v = 0; v < views; ++v) {
    const PixelTrees::Entry& pixels = trees->Get(v, stride);
    out.r2p.push_back(pixels.tree->Knn(
        cloud.middleCols(static_cast<Eigen::Index>(v) * per_view, per_view), pixels_per_point));
    out.p2r.push_back(cloud_tree.Knn(pixels.pixels, 1, KdTree::QueryOrder::kAsGiven));
  }
  return out;
}

}  // namespace

FusionIndices BuildFusionIndices(const PointPyramid& pyramid,
                                 const std::vector<XyzMap>& maps,
                                 const FusionOptions& options) {
  const int layers = static_cast<int>(pyramid.xyz.size());
  options.Check(layers);
  SYMFM6D_CHECK(!maps.empty(), "BuildFusionIndices: no XYZ maps");
  for (size_t v = 0; v < maps.size(); ++v) {
    SYMFM6D_CHECK(maps[v].width == maps[0].width && maps[v].height == maps[0].height,
                  "BuildFusionIndices: view ", v, " is ", maps[v].width, "x", maps[v].height,
                  " but view 0 is ", maps[0].width, "x", maps[0].height);
  }
  PixelTrees trees(maps);
  FusionIndices out;
  for (int i = 0; i < layers; ++i) {
    out.encoder.push_back(StageIndices(pyramid.Kept(i), &trees, maps.size(),
                                       options.encoder_strides[i], options.pixels_per_point));
  }
  for (size_t j = 0; j < options.decoder_strides.size(); ++j) {
    out.decoder.push_back(StageIndices(pyramid.xyz[layers - 1 - j], &trees, maps.size(),
                                       options.decoder_strides[j], options.pixels_per_point));
  }
  return out;
}

}  // namespace symfm6d::preprocess
