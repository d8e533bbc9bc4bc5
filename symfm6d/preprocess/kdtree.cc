// KdTree (neighbours.h): a static 3-D k-d tree of our own, built for the preprocessing's many
// small exact searches (those that SelfKnn's grids and the fusion's image-plane grids leave, and
// every search of maps without a camera). Against nanoflann, which it replaced, it
// - keeps a tight bounding box per node, which prunes more (and never wrongly: see BoxDistance);
// - stores each leaf's points contiguously, coordinate by coordinate, so that a leaf's distances
//   are one vectorised loop, and picks its candidates without a branch per point;
// - ranks candidates by one integer key (distance bits, then index), so that ties go to the lower
//   index and the result does not depend on the search order;
// - seeds each search with the previous query's neighbours (queries in spatial order), which
//   start it with a bound close to the final one.
// A full-size 3-view sample's 16-NN took 44 ms with nanoflann and 29 ms with this tree (README);
// SelfKnn now does it in 22 ms (tree build included: 36 ms against 22).
#include "symfm6d/core/check.h"
#include "symfm6d/preprocess/neighbours.h"
#include "symfm6d/preprocess/rank_key.h"

#include <algorithm>
#include <limits>
#include <utility>

namespace symfm6d::preprocess {
namespace {

// Leaves hold at most this many points (median splits: at least half as many). 16, 24 and 48
// were within 3 % of each other.
constexpr int32_t kLeafSize = 24;
static_assert(kLeafSize <= 32, "a leaf's candidates are a 32-bit mask");

// A node of the tree: a leaf, or a split of its points in two halves along the longest side of
// their box.
struct Node {
  float lo[3], hi[3];   // Tight bounding box of the node's points.
  int32_t begin, end;   // Its points, in leaf order.
  int32_t first_child;  // The children are first_child and first_child + 1; −1 for a leaf.
};

// Squared distance from `q` to the node's box. Float rounding is monotonic, so it never exceeds
// the computed squared distance (same order of operations) of any point in the box.
inline float BoxDistance(const Node& node, const float* q) {
  float d = 0;
  for (int a = 0; a < 3; ++a) {
    const float gap = std::max({node.lo[a] - q[a], q[a] - node.hi[a], 0.0f});
    d += gap * gap;
  }
  return d;
}

// The k nearest candidates offered so far, by rank (RankKey): the result does not depend on the
// order in which points are offered. Until k were accepted, the missing ones are placeholders
// that rank like a point at the bound with index 0, so that only points strictly nearer than the
// bound are accepted.
class KnnResult {
 public:
  /// `keys`: room for k entries, nearest first.
  KnnResult(int k, uint64_t* keys, float bound)
      : k_(k), keys_(keys), placeholder_(RankKey(bound, 0)) {
    std::fill_n(keys_, k_, placeholder_);
  }
  /// The k-th squared distance so far (the bound until k were accepted).
  float worst_distance() const { return KeyDistance(keys_[k_ - 1]); }
  bool full() const { return keys_[k_ - 1] < placeholder_; }
  void Offer(uint64_t key) {
    if (key >= keys_[k_ - 1]) return;
    int at = k_ - 1;
    for (; at > 0 && keys_[at - 1] > key; --at) keys_[at] = keys_[at - 1];
    keys_[at] = key;
  }
  /// Starts from k distinct candidates (`keys`, any order) that the search will skip:
  /// seeded[index] == tag for each of them.
  void Seed(const uint64_t* keys, const uint32_t* seeded, uint32_t tag) {
    for (int i = 0; i < k_; ++i) {  // Insertion sort: the seeds come almost sorted.
      int at = i;
      for (; at > 0 && keys_[at - 1] > keys[i]; --at) keys_[at] = keys_[at - 1];
      keys_[at] = keys[i];
    }
    seeded_ = seeded, tag_ = tag;
  }
  const uint32_t* seeded() const { return seeded_; }
  uint32_t tag() const { return tag_; }

 private:
  int k_;
  uint64_t* keys_;
  uint64_t placeholder_;
  const uint32_t* seeded_ = nullptr;
  uint32_t tag_ = 0;
};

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

struct KdTree::Impl {
  const Eigen::Matrix3Xf* points;
  std::vector<Node> nodes;  // nodes[0] is the root.
  // The points in leaf order: coordinates and their columns in `points`.
  std::vector<float> x, y, z;
  std::vector<uint32_t> index;

  explicit Impl(const Eigen::Matrix3Xf* cloud) : points(cloud) {
    const size_t n = static_cast<size_t>(cloud->cols());
    std::vector<Entry> entries(n);
    for (size_t j = 0; j < n; ++j) {
      std::copy_n(cloud->col(static_cast<Eigen::Index>(j)).data(), 3, entries[j].p);
      entries[j].index = static_cast<uint32_t>(j);
    }
    nodes.reserve(4 * (n / kLeafSize + 1));
    nodes.emplace_back();
    Build(0, entries, 0, static_cast<int32_t>(n));
    x.resize(n), y.resize(n), z.resize(n), index.resize(n);
    for (size_t j = 0; j < n; ++j) {
      x[j] = entries[j].p[0], y[j] = entries[j].p[1], z[j] = entries[j].p[2];
      index[j] = entries[j].index;
    }
  }

  // A point while the tree is built: moved by value, so that the partitions read no other array.
  struct Entry {
    float p[3];
    uint32_t index;
  };

  // Fills nodes[id] with entries[begin, end): a leaf, or two halves split at the median of the
  // longest side of their box.
  void Build(size_t id, std::vector<Entry>& entries, int32_t begin, int32_t end) {
    Node node;
    node.begin = begin, node.end = end, node.first_child = -1;
    std::copy_n(entries[static_cast<size_t>(begin)].p, 3, node.lo);
    std::copy_n(node.lo, 3, node.hi);
    for (int32_t i = begin + 1; i < end; ++i) {
      const float* p = entries[static_cast<size_t>(i)].p;
      for (int a = 0; a < 3; ++a) {
        node.lo[a] = std::min(node.lo[a], p[a]);
        node.hi[a] = std::max(node.hi[a], p[a]);
      }
    }
    if (end - begin > kLeafSize) {
      int axis = 0;
      for (int a = 1; a < 3; ++a) {
        if (node.hi[a] - node.lo[a] > node.hi[axis] - node.lo[axis]) axis = a;
      }
      const int32_t middle = begin + (end - begin) / 2;
      std::nth_element(entries.begin() + begin, entries.begin() + middle, entries.begin() + end,
                       [axis](const Entry& a, const Entry& b) { return a.p[axis] < b.p[axis]; });
      node.first_child = static_cast<int32_t>(nodes.size());
      nodes.emplace_back();
      nodes.emplace_back();
      Build(static_cast<size_t>(node.first_child), entries, begin, middle);
      Build(static_cast<size_t>(node.first_child) + 1, entries, middle, end);
    }
    nodes[id] = node;
  }

  // Offers every point of the subtree whose box is not farther than the bound to `result`, the
  // nearer child first. Every point that can rank before the bound is offered (box distances
  // never exceed point distances), so the result is exact whatever the bound started at.
  void Search(const Node& node, const float* q, KnnResult& result) const {
    if (node.first_child < 0) {
      const int32_t b = node.begin, count = node.end - node.begin;
      float distances[kLeafSize];
      for (int32_t i = 0; i < count; ++i) {  // nanoflann's order of operations.
        const float dx = q[0] - x[b + i], dy = q[1] - y[b + i], dz = q[2] - z[b + i];
        distances[i] = dx * dx + dy * dy + dz * dz;
      }
      // The candidates as a bit mask, without a branch per point (they are unpredictable).
      const float worst = result.worst_distance();
      uint32_t candidates = 0;
      for (int32_t i = 0; i < count; ++i)
        candidates |= static_cast<uint32_t>(distances[i] <= worst) << i;
      if (const uint32_t* seeded = result.seeded()) {
        const uint32_t tag = result.tag();
        for (int32_t i = 0; i < count; ++i)
          candidates &= ~(static_cast<uint32_t>(seeded[index[b + i]] == tag) << i);
      }
      for (; candidates != 0; candidates &= candidates - 1) {
        const int i = __builtin_ctz(candidates);
        result.Offer(RankKey(distances[i], index[b + i]));
      }
      return;
    }
    const Node& left = nodes[static_cast<size_t>(node.first_child)];
    const Node& right = nodes[static_cast<size_t>(node.first_child) + 1];
    const float d_left = BoxDistance(left, q), d_right = BoxDistance(right, q);
    const bool left_first = d_left <= d_right;
    const Node* nearer = left_first ? &left : &right;
    const Node* farther = left_first ? &right : &left;
    const float d_nearer = left_first ? d_left : d_right, d_farther = left_first ? d_right : d_left;
    if (d_nearer <= result.worst_distance()) Search(*nearer, q, result);
    if (d_farther <= result.worst_distance()) Search(*farther, q, result);
  }
  void Search(const float* q, KnnResult& result) const { Search(nodes[0], q, result); }
};

KdTree::KdTree(const Eigen::Matrix3Xf& points) {
  SYMFM6D_CHECK(points.cols() >= 1, "KdTree: empty cloud");
  SYMFM6D_CHECK(points.cols() < std::numeric_limits<int32_t>::max(), "KdTree: ", points.cols(),
                " points are too many");
  SYMFM6D_CHECK_FINITE(points, "KdTree: points");
  impl_ = std::make_unique<Impl>(&points);
}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

int64_t KdTree::size() const { return impl_->points->cols(); }

std::vector<int64_t> KdTree::Knn(const Eigen::Matrix3Xf& queries, int k, QueryOrder order) const {
  SYMFM6D_CHECK(k >= 1 && k <= size(), "Knn: k = ", k, " but the cloud has ", size(), " points");
  SYMFM6D_CHECK_FINITE(queries, "Knn: queries");
  const size_t m = static_cast<size_t>(queries.cols());
  std::vector<int64_t> out(m * static_cast<size_t>(k));
  std::vector<uint32_t> visit;
  if (order == QueryOrder::kSpatial) {
    // A self-search visits the points in the tree's own (spatially coherent) order.
    visit = &queries == impl_->points ? impl_->index : MortonOrder(queries);
  }
  const Impl& tree = *impl_;
  const Eigen::Matrix3Xf& support = *tree.points;
  std::vector<uint64_t> keys(static_cast<size_t>(k)), seeds(static_cast<size_t>(k));
  std::vector<uint32_t> seeded(tree.index.size(), 0);
  // The previous query's k neighbours seed the next search: queries visited in spatial order
  // share most of their neighbours, so the search starts with a bound close to the final one and
  // prunes most of the tree.
  for (size_t step = 0; step < m; ++step) {
    const Eigen::Index q =
        visit.empty() ? static_cast<Eigen::Index>(step) : static_cast<Eigen::Index>(visit[step]);
    const float* query = queries.col(q).data();
    KnnResult result(k, keys.data(), std::numeric_limits<float>::infinity());
    if (step > 0) {
      const uint32_t tag = static_cast<uint32_t>(step);
      for (uint64_t& seed : seeds) {
        const uint32_t index = KeyIndex(seed);
        const float* p = support.col(index).data();
        const float dx = query[0] - p[0], dy = query[1] - p[1], dz = query[2] - p[2];
        seed = RankKey(dx * dx + dy * dy + dz * dz, index);
        seeded[index] = tag;
      }
      result.Seed(seeds.data(), seeded.data(), tag);
    }
    tree.Search(query, result);
    int64_t* row = &out[static_cast<size_t>(q) * k];
    for (int j = 0; j < k; ++j) row[j] = KeyIndex(keys[static_cast<size_t>(j)]);
    seeds.swap(keys);
  }
  return out;
}

int64_t KdTree::NearestWithin(const Eigen::Vector3f& query, float max_squared_distance) const {
  uint64_t key = 0;
  KnnResult result(1, &key, max_squared_distance);
  impl_->Search(query.data(), result);
  return result.full() ? static_cast<int64_t>(KeyIndex(key)) : -1;
}

}  // namespace symfm6d::preprocess
