// SelfKnn (neighbours.h): the k nearest points of every point of a cloud through grids of cubes,
// for the point pyramid's 16-NN. The points are bucketed into cubes of side h, stored column by
// column (x, y) and, within a column, by height (z). The points of one cube share their
// candidates: the 3×3×3 cubes around it. A point's k nearest among them are its k nearest overall
// when at least k lie nearer than the block's border (h plus the point's distance to its own
// cube's nearest face): everything outside is at least that far. Points in sparser regions, for
// which fewer do, try again in grids of cubes 2, 4 and 8 times larger; the last few are compared
// with every point (or searched in a k-d tree when there are more than 64).
#include "symfm6d/core/check.h"
#include "symfm6d/core/vector_clones.h"
#include "symfm6d/preprocess/neighbours.h"
#include "symfm6d/preprocess/rank_key.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <utility>

namespace symfm6d::preprocess {
namespace {

// Points in a point's own cube that the cube side aims at. 6 to 20 were within 10 % on 3- and
// 5-view samples.
constexpr double kOccupancy = 8;

// Squared distances from q to `count` candidates (coordinates one array each), summed in
// KdTree's order.
SYMFM6D_VECTOR_CLONES void Distances(const float* __restrict xs,
                                     const float* __restrict ys,
                                     const float* __restrict zs,
                                     int count,
                                     const float* q,
                                     float* __restrict out) {
  const float qx = q[0], qy = q[1], qz = q[2];
  for (int j = 0; j < count; ++j) {
    const float dx = qx - xs[j], dy = qy - ys[j], dz = qz - zs[j];
    out[j] = dx * dx + dy * dy + dz * dz;
  }
}

// The k smallest of `count` distinct keys, in order, as indices into out, and the k-th key: each
// key's rank is the number of smaller keys (a loop that vectorises, with no branch per
// comparison).
SYMFM6D_VECTOR_CLONES uint64_t SmallestKeys(const uint64_t* __restrict keys,
                                            int count,
                                            int k,
                                            int64_t* __restrict out) {
  uint64_t kth = 0;
  for (int i = 0; i < count; ++i) {
    const uint64_t key = keys[i];
    int rank = 0;
    for (int j = 0; j < count; ++j) rank += keys[j] < key;
    if (rank < k) out[rank] = KeyIndex(key);
    if (rank == k - 1) kth = key;
  }
  return kth;
}

// The value below which a fraction of `values` lies (nth_element on a copy).
float Quantile(std::vector<float> values, double fraction) {
  const auto at = static_cast<size_t>(fraction * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(at), values.end());
  return values[at];
}

// The cloud's points bucketed into cubes of side h from `lo`: sorted by column (x, y), then by
// height (z), coordinates one array each.
struct CubeGrid {
  CubeGrid(const Eigen::Matrix3Xf& cloud,
           const Eigen::Vector3f& lo,
           const Eigen::Vector3f& hi,
           double side)
      : h(static_cast<float>(side)), lo(lo) {
    nx = static_cast<int>((static_cast<double>(hi.x()) - lo.x()) / side) + 1;
    ny = static_cast<int>((static_cast<double>(hi.y()) - lo.y()) / side) + 1;
    nz = static_cast<int>((static_cast<double>(hi.z()) - lo.z()) / side) + 1;
    inverse_h = static_cast<float>(1 / side);
    const size_t n = static_cast<size_t>(cloud.cols());
    // Counting sorts: by height, then (stably) by column.
    std::vector<int32_t> column_of(n), height_of(n);
    std::vector<int32_t> height_start(static_cast<size_t>(nz) + 1, 0);
    column_start.assign(static_cast<size_t>(nx) * ny + 1, 0);
    for (size_t i = 0; i < n; ++i) {
      const float* p = cloud.col(static_cast<Eigen::Index>(i)).data();
      column_of[i] = Column(p);
      height_of[i] = Height(p[2]);
      ++height_start[static_cast<size_t>(height_of[i]) + 1];
      ++column_start[static_cast<size_t>(column_of[i]) + 1];
    }
    for (size_t z = 1; z < height_start.size(); ++z) height_start[z] += height_start[z - 1];
    for (size_t c = 1; c < column_start.size(); ++c) column_start[c] += column_start[c - 1];
    std::vector<int32_t> by_height(n);
    for (size_t i = 0; i < n; ++i) {
      by_height[static_cast<size_t>(height_start[static_cast<size_t>(height_of[i])]++)] =
          static_cast<int32_t>(i);
    }
    x.resize(n), y.resize(n), z.resize(n), index.resize(n), height.resize(n);
    std::vector<int32_t> next(column_start.begin(), column_start.end() - 1);
    for (const int32_t i : by_height) {
      const auto at =
          static_cast<size_t>(next[static_cast<size_t>(column_of[static_cast<size_t>(i)])]++);
      x[at] = cloud(0, i), y[at] = cloud(1, i), z[at] = cloud(2, i);
      index[at] = i;
      height[at] = height_of[static_cast<size_t>(i)];
    }
  }
  /// The mean number of points in a point's own cube.
  double MeanOccupancy() const {
    double sum = 0;
    for (size_t column = 0; column + 1 < column_start.size(); ++column) {
      for (int32_t b = column_start[column]; b < column_start[column + 1];) {
        int32_t e = b;
        while (e < column_start[column + 1] &&
               height[static_cast<size_t>(e)] == height[static_cast<size_t>(b)])
          ++e;
        sum += static_cast<double>(e - b) * (e - b);
        b = e;
      }
    }
    return sum / std::max<size_t>(x.size(), 1);
  }
  int Cell(float value, float origin, int cells) const {
    return std::clamp(static_cast<int>((value - origin) * inverse_h), 0, cells - 1);
  }
  int32_t Column(const float* p) const {
    return Cell(p[1], lo.y(), ny) * nx + Cell(p[0], lo.x(), nx);
  }
  int32_t Height(float value) const { return Cell(value, lo.z(), nz); }

  float h, inverse_h;
  Eigen::Vector3f lo;
  int nx, ny, nz;
  std::vector<int32_t> column_start;  // nx·ny + 1.
  std::vector<float> x, y, z;
  std::vector<int32_t> index, height;
};

// The search of one grid's cubes for their queries.
class CubeSearch {
 public:
  CubeSearch(const CubeGrid& grid, int k, std::vector<int64_t>* out)
      : grid_(grid), k_(k), out_(out) {}

  /// Gathers the candidates of the 3×3×3 cubes around cube (cx, cy, cz).
  void Gather(int cx, int cy, int cz) {
    cx_ = cx, cy_ = cy, cz_ = cz;
    size_t total = 0;
    runs_.clear();
    for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, grid_.ny - 1); ++y) {
      for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, grid_.nx - 1); ++x) {
        const size_t c = static_cast<size_t>(y) * grid_.nx + x;
        int32_t b = grid_.column_start[c];
        const int32_t e = grid_.column_start[c + 1];
        if (e - b > 32) {  // A tall column (a surface along z): binary search.
          b = static_cast<int32_t>(std::lower_bound(&grid_.height[static_cast<size_t>(b)],
                                                    &grid_.height[static_cast<size_t>(e)], cz - 1) -
                                   grid_.height.data());
        }
        while (b < e && grid_.height[static_cast<size_t>(b)] < cz - 1) ++b;
        int32_t f = b;
        while (f < e && grid_.height[static_cast<size_t>(f)] <= cz + 1) ++f;
        if (f > b) runs_.emplace_back(b, f - b), total += static_cast<size_t>(f - b);
      }
    }
    if (x_.size() < total) {
      for (auto* v : {&x_, &y_, &z_, &distances_}) v->resize(2 * total);
      index_.resize(2 * total);
      keys_.resize(2 * total);
    }
    size_t at = 0;
    for (const auto& [b, count] : runs_) {
      const size_t bytes = static_cast<size_t>(count) * sizeof(float);
      const auto from = static_cast<size_t>(b);
      std::memcpy(&x_[at], &grid_.x[from], bytes);
      std::memcpy(&y_[at], &grid_.y[from], bytes);
      std::memcpy(&z_[at], &grid_.z[from], bytes);
      std::memcpy(&index_[at], &grid_.index[from], bytes);
      at += static_cast<size_t>(count);
    }
    count_ = static_cast<int>(total);
  }

  /// Whether query q (point `query` of the cloud, in the gathered cube) settles among the
  /// candidates; if so, its k nearest are written.
  bool Settle(const float* q, int32_t query) {
    const float x0 = grid_.lo.x() + cx_ * grid_.h, y0 = grid_.lo.y() + cy_ * grid_.h;
    const float z0 = grid_.lo.z() + cz_ * grid_.h, h = grid_.h;
    const float edge =
        std::min({q[0] - x0, x0 + h - q[0], q[1] - y0, y0 + h - q[1], q[2] - z0, z0 + h - q[2]});
    // Float rounding of the cube positions, with room to spare.
    const float bound = h * (1 - 1e-3f) + std::max(edge, 0.f);
    const float limit = bound * bound;
    Distances(x_.data(), y_.data(), z_.data(), count_, q, distances_.data());
    // The candidates nearer than `below`: when at least k are, they hold the k nearest. First
    // just beyond the previous query's k-th distance (a neighbour's, usually about the same),
    // which keeps few candidates to rank, then the bound itself.
    auto keep = [&](float below) {
      int m = 0;
      for (int j = 0; j < count_; ++j) {
        keys_[static_cast<size_t>(m)] =
            RankKey(distances_[static_cast<size_t>(j)],
                    static_cast<uint32_t>(index_[static_cast<size_t>(j)]));
        m += distances_[static_cast<size_t>(j)] < below;
      }
      return m;
    };
    const float guess = std::min(limit, 1.3f * last_kth_);
    int m = keep(guess);
    if (m < k_ && guess < limit) m = keep(limit);
    if (m < k_) return false;
    if (m > 2 * k_) {  // Ranks cost m²: take the k smallest first.
      std::nth_element(keys_.begin(), keys_.begin() + (k_ - 1), keys_.begin() + m);
      m = k_;
    }
    int64_t* row = &(*out_)[static_cast<size_t>(query) * k_];
    last_kth_ = KeyDistance(SmallestKeys(keys_.data(), m, k_, row));
    return true;
  }

 private:
  const CubeGrid& grid_;
  int k_;
  std::vector<int64_t>* out_;
  int cx_ = 0, cy_ = 0, cz_ = 0, count_ = 0;
  float last_kth_ = std::numeric_limits<float>::infinity();
  std::vector<std::pair<int32_t, int32_t>> runs_;
  std::vector<float> x_, y_, z_, distances_;
  std::vector<int32_t> index_;
  std::vector<uint64_t> keys_;
};

}  // namespace

std::vector<int64_t> SelfKnn(const Eigen::Matrix3Xf& cloud, int k) {
  const Eigen::Index n = cloud.cols();
  SYMFM6D_CHECK(k >= 1 && k <= n, "SelfKnn: k = ", k, " for ", n, " points");
  SYMFM6D_CHECK_FINITE(cloud, "SelfKnn: cloud");
  const Eigen::Vector3f lo = cloud.rowwise().minCoeff(), hi = cloud.rowwise().maxCoeff();
  // The cube side: points on surfaces seen along z, about n / area per square metre over the
  // central 96 % of the cloud's x-y extent, so that the k nearest lie within about h.
  std::vector<float> xs(cloud.row(0).begin(), cloud.row(0).end());
  std::vector<float> ys(cloud.row(1).begin(), cloud.row(1).end());
  const double area = std::max(static_cast<double>(Quantile(xs, 0.98) - Quantile(xs, 0.02)) *
                                   (Quantile(ys, 0.98) - Quantile(ys, 0.02)),
                               1e-12);
  const Eigen::Vector3d extent = (hi - lo).cast<double>();
  double h = 1.2 * std::sqrt(k * area / (M_PI * static_cast<double>(n)));
  // At most about 4 columns per point, and cubes well above float rounding.
  const double h_min = std::max(std::sqrt(extent.x() * extent.y() / (4.0 * static_cast<double>(n))),
                                1e-4 * std::max(extent.maxCoeff(), 1e-3));
  h = std::max(h, h_min);
  std::vector<int64_t> out(static_cast<size_t>(n) * k);
  // Level 0: every point, cube by cube in the grid's order.
  std::vector<int32_t> pending;
  {
    // The estimate assumed even density; correct it by the cubes' occupancy (on surfaces the
    // points per cube grow as h²): about 8 points in a point's own cube.
    auto grid = std::make_unique<CubeGrid>(cloud, lo, hi, h);
    const double scale = std::sqrt(kOccupancy / std::max(grid->MeanOccupancy(), 1e-9));
    if (std::abs(scale - 1) > 0.1) {
      h = std::max(h * std::clamp(scale, 0.25, 4.0), h_min);
      grid = std::make_unique<CubeGrid>(cloud, lo, hi, h);
    }
    const CubeGrid& g0 = *grid;
    CubeSearch search(g0, k, &out);
    for (size_t column = 0; column + 1 < g0.column_start.size(); ++column) {
      const int cx = static_cast<int>(column % static_cast<size_t>(g0.nx));
      const int cy = static_cast<int>(column / static_cast<size_t>(g0.nx));
      for (int32_t g = g0.column_start[column]; g < g0.column_start[column + 1];) {
        const int32_t cz = g0.height[static_cast<size_t>(g)];
        search.Gather(cx, cy, cz);
        for (; g < g0.column_start[column + 1] && g0.height[static_cast<size_t>(g)] == cz; ++g) {
          const float q[3] = {g0.x[static_cast<size_t>(g)], g0.y[static_cast<size_t>(g)],
                              g0.z[static_cast<size_t>(g)]};
          if (!search.Settle(q, g0.index[static_cast<size_t>(g)])) {
            pending.push_back(g0.index[static_cast<size_t>(g)]);
          }
        }
      }
    }
  }
  // Levels 1 to 3: the points left, in cubes 2, 4 and 8 times larger, grouped by cube.
  constexpr int kLevels = 3;
  for (int level = 1; level <= kLevels && !pending.empty(); ++level) {
    h *= 2;
    const CubeGrid grid(cloud, lo, hi, h);
    CubeSearch search(grid, k, &out);
    std::vector<std::pair<int64_t, int32_t>> by_cube;
    by_cube.reserve(pending.size());
    for (const int32_t i : pending) {
      const float* p = cloud.col(i).data();
      by_cube.emplace_back(static_cast<int64_t>(grid.Column(p)) * grid.nz + grid.Height(p[2]), i);
    }
    std::sort(by_cube.begin(), by_cube.end());
    std::vector<int32_t> still;
    for (size_t g = 0; g < by_cube.size();) {
      const int64_t cube = by_cube[g].first;
      const auto column = static_cast<int>(cube / grid.nz);
      search.Gather(column % grid.nx, column / grid.nx, static_cast<int>(cube % grid.nz));
      for (; g < by_cube.size() && by_cube[g].first == cube; ++g) {
        const int32_t i = by_cube[g].second;
        if (!search.Settle(cloud.col(i).data(), i)) still.push_back(i);
      }
    }
    pending = std::move(still);
  }
  // The last (isolated points): a k-d tree of every point, or every point for a few.
  if (pending.size() > 64) {
    Eigen::Matrix3Xf queries(3, static_cast<Eigen::Index>(pending.size()));
    for (size_t i = 0; i < pending.size(); ++i) {
      queries.col(static_cast<Eigen::Index>(i)) = cloud.col(pending[i]);
    }
    const std::vector<int64_t> found = KdTree(cloud).Knn(queries, k);
    for (size_t i = 0; i < pending.size(); ++i) {
      std::copy_n(&found[i * static_cast<size_t>(k)], k, &out[static_cast<size_t>(pending[i]) * k]);
    }
    return out;
  }
  std::vector<uint64_t> keys(static_cast<size_t>(n));
  for (const int32_t i : pending) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const float dx = cloud(0, i) - cloud(0, j), dy = cloud(1, i) - cloud(1, j),
                  dz = cloud(2, i) - cloud(2, j);
      keys[static_cast<size_t>(j)] = RankKey(dx * dx + dy * dy + dz * dz, static_cast<uint32_t>(j));
    }
    std::nth_element(keys.begin(), keys.begin() + (k - 1), keys.end());
    std::sort(keys.begin(), keys.begin() + k);
    for (int j = 0; j < k; ++j) {
      out[static_cast<size_t>(i) * k + j] = KeyIndex(keys[static_cast<size_t>(j)]);
    }
  }
  return out;
}

}  // namespace symfm6d::preprocess
