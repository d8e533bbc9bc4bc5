#include "symfm6d/preprocess/neighbours.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/vector_clones.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <map>
#include <utility>

namespace symfm6d::preprocess {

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

namespace {

// A k-d tree over a cloud that outlives it, built on first use.
class LazyTree {
 public:
  explicit LazyTree(const Eigen::Matrix3Xf& cloud) : cloud_(cloud) {}
  const KdTree& operator*() {
    if (!tree_) tree_ = std::make_unique<KdTree>(cloud_);
    return *tree_;
  }
  const KdTree* operator->() { return &**this; }

 private:
  const Eigen::Matrix3Xf& cloud_;
  std::unique_ptr<KdTree> tree_;
};

// cld_interp_idx of one layer: the nearest kept point of every point of `cloud`. The kept point
// nearest to a point lies among its k nearest points whenever any kept point does (all points
// nearer than the k-th are in the list), so it is the first kept one of the list, found without
// a search; only points with no kept point among their k neighbours (about (3/4)^16 = 1 % of
// them for k = 16) are searched in a tree of the kept points. Kept points keep their order, so
// ties go to the lower index as in a separate 1-NN search.
std::vector<int64_t> NearestKept(const Eigen::Matrix3Xf& cloud,
                                 const Eigen::Matrix3Xf& kept_points,
                                 LazyTree& kept_tree,
                                 const std::vector<int64_t>& neighbours,
                                 const PyramidOptions& options) {
  const Eigen::Index n = cloud.cols(), kept = kept_points.cols();
  const int s = options.sub_sampling, k = options.knn;
  std::vector<int64_t> nearest(static_cast<size_t>(n), -1);
  std::vector<Eigen::Index> missing;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) {
      const int64_t neighbour = neighbours[static_cast<size_t>(i) * k + j];
      if (options.stride_sub_sampling ? neighbour % s == 0 : neighbour < kept) {
        nearest[static_cast<size_t>(i)] = options.stride_sub_sampling ? neighbour / s : neighbour;
        break;
      }
    }
    if (nearest[static_cast<size_t>(i)] < 0) missing.push_back(i);
  }
  if (!missing.empty()) {
    Eigen::Matrix3Xf queries(3, static_cast<Eigen::Index>(missing.size()));
    for (size_t m = 0; m < missing.size(); ++m)
      queries.col(static_cast<Eigen::Index>(m)) = cloud.col(missing[m]);
    const std::vector<int64_t> found = kept_tree->Knn(queries, 1);
    for (size_t m = 0; m < missing.size(); ++m) nearest[static_cast<size_t>(missing[m])] = found[m];
  }
  return nearest;
}

}  // namespace

PointPyramid BuildPointPyramid(const Eigen::Matrix3Xf& cloud, const PyramidOptions& options) {
  options.Check();
  SYMFM6D_CHECK_FINITE(cloud, "BuildPointPyramid: cloud");
  int64_t divisor = 1;
  for (int i = 0; i < options.num_layers; ++i) divisor *= options.sub_sampling;
  SYMFM6D_CHECK(cloud.cols() % divisor == 0, "BuildPointPyramid: ", cloud.cols(),
                " points are not a multiple of ", divisor, " (sub_sampling^num_layers)");
  PointPyramid pyramid;
  pyramid.xyz.reserve(static_cast<size_t>(options.num_layers));
  pyramid.xyz.push_back(cloud);
  for (int layer = 0; layer < options.num_layers; ++layer) {
    const Eigen::Matrix3Xf& current = pyramid.xyz[static_cast<size_t>(layer)];
    const Eigen::Index n = current.cols(), kept = n / options.sub_sampling;
    SYMFM6D_CHECK(n >= options.knn, "BuildPointPyramid: layer ", layer, " has ", n,
                  " points, fewer than knn = ", options.knn);
    std::vector<int64_t> neighbours = SelfKnn(current, options.knn);
    Eigen::Matrix3Xf sub(3, kept);
    std::vector<int64_t> pool(static_cast<size_t>(kept) * options.knn);
    for (Eigen::Index j = 0; j < kept; ++j) {
      const Eigen::Index source = options.stride_sub_sampling ? j * options.sub_sampling : j;
      sub.col(j) = current.col(source);
      std::copy_n(neighbours.begin() + source * options.knn, options.knn,
                  pool.begin() + j * options.knn);
    }
    const bool last = layer + 1 == options.num_layers;
    if (last) {
      pyramid.last_sub = std::move(sub);
    } else {
      pyramid.xyz.push_back(std::move(sub));
    }
    const Eigen::Matrix3Xf& kept_points = last ? pyramid.last_sub : pyramid.xyz.back();
    LazyTree kept_tree(kept_points);
    pyramid.upsample.push_back(NearestKept(current, kept_points, kept_tree, neighbours, options));
    pyramid.neighbours.push_back(std::move(neighbours));
    pyramid.pool.push_back(std::move(pool));
  }
  return pyramid;
}

XyzMap XyzMap::Downsample(int stride) const {
  SYMFM6D_CHECK(stride >= 1, "XyzMap::Downsample: stride must be >= 1");
  SYMFM6D_CHECK(xyz.size() == static_cast<size_t>(width) * height * 3, "XyzMap: ", xyz.size(),
                " values for ", width, "x", height);
  XyzMap out;
  out.camera = camera;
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
  size_t size() const { return maps_.size(); }
  const XyzMap& map(size_t view) const { return maps_[view]; }
  /// The stride-s pixels of a view (no tree).
  const Eigen::Matrix3Xf& Pixels(size_t view, int stride) { return Slot(view, stride).pixels; }
  /// The pixels and their tree.
  const Entry& Get(size_t view, int stride) {
    Entry& slot = Slot(view, stride);
    if (!slot.tree) slot.tree = std::make_unique<KdTree>(slot.pixels);
    return slot;
  }

 private:
  Entry& Slot(size_t view, int stride) {
    auto& slot = cache_[{view, stride}];
    if (!slot) {
      slot = std::make_unique<Entry>();
      slot->pixels = maps_[view].Downsample(stride).Points();
    }
    return *slot;
  }

  const std::vector<XyzMap>& maps_;
  std::map<std::pair<size_t, int>, std::unique_ptr<Entry>> cache_;
};

// The k nearest candidates seen so far, sorted by squared distance (ties in the order offered).
class TopK {
 public:
  explicit TopK(int k)
      : k_(k), distances_(static_cast<size_t>(k)), indices_(static_cast<size_t>(k)) {}
  void Reset() {
    count_ = 0;
    worst_ = std::numeric_limits<float>::max();
  }
  bool full() const { return count_ == k_; }
  /// The k-th distance, or the float maximum until k were offered.
  float worst() const { return worst_; }
  void Offer(float distance, int64_t index) {
    if (!(distance < worst_)) return;
    int at = full() ? k_ - 1 : count_++;
    for (; at > 0 && distances_[at - 1] > distance; --at) {
      distances_[at] = distances_[at - 1];
      indices_[at] = indices_[at - 1];
    }
    distances_[at] = distance;
    indices_[at] = index;
    if (full()) worst_ = distances_[k_ - 1];
  }
  void Write(int64_t* out) const { std::copy(indices_.begin(), indices_.end(), out); }

 private:
  int k_, count_ = 0;
  float worst_ = std::numeric_limits<float>::max();
  std::vector<float> distances_;
  std::vector<int64_t> indices_;
};

// Squared distance in KdTree's (and nanoflann's) order of operations, so that all searches rank
// alike.
inline float SquaredDistance(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// The longest ray direction |(x/z, y/z, 1)| of the pixels in [u0, u1] × [v0, v1]: at a corner.
double LongestRay(const MapCamera& cam, double u0, double u1, double v0, double v1) {
  double rho = 0;
  for (const double u : {u0, u1}) {
    for (const double v : {v0, v1}) {
      const double x = (u - cam.cx) / cam.fx, y = (v - cam.cy) / cam.fy;
      rho = std::max(rho, std::sqrt(1 + x * x + y * y));
    }
  }
  return rho;
}

// r2p of one view through image windows (see BuildFusionIndices): the k nearest pixels of the
// stride-s grid of `map` (full resolution, with a camera) to every query, nearest first.
// `pixels` is that grid (map.Downsample(stride).Points()).
std::vector<int64_t> WindowKnn(const XyzMap& map,
                               int stride,
                               const Eigen::Matrix3Xf& pixels,
                               const Eigen::Matrix3Xf& queries,
                               int k) {
  const MapCamera& cam = *map.camera;
  const int grid_w = (map.width + stride - 1) / stride, grid_h = (map.height + stride - 1) / stride;
  SYMFM6D_CHECK(pixels.cols() == static_cast<Eigen::Index>(grid_w) * grid_h,
                "WindowKnn: the pixel grid does not match the map");
  SYMFM6D_CHECK(k <= grid_w * grid_h, "BuildFusionIndices: ", k,
                " pixel neighbours but the stride-", stride, " map has ", grid_w * grid_h,
                " pixels");
  // The longest ray direction of any pixel: at a corner of the image.
  const double rho = LongestRay(cam, 0, map.width - 1.0, 0, map.height - 1.0);
  const double inverse_f_rho = 1.0 / (std::max(cam.fx, cam.fy) * rho);
  // Map positions carry float rounding (~1e-7 m): keep the bound this much on the safe side.
  constexpr double kSlack_m = 1e-5;
  const Eigen::Matrix3f cam_from_map = cam.map_from_cam_rotation.transpose();
  std::vector<int64_t> out(static_cast<size_t>(queries.cols()) * k);
  TopK best(k);
  for (Eigen::Index q = 0; q < queries.cols(); ++q) {
    const Eigen::Vector3f query = queries.col(q);
    const Eigen::Vector3f in_cam = cam_from_map * (query - cam.centre);
    best.Reset();
    // The pixels c0..c1 of grid row r: contiguous.
    auto visit = [&](int r, int c0, int c1) {
      if (r < 0 || r >= grid_h) return;
      c0 = std::max(c0, 0);
      c1 = std::min(c1, grid_w - 1);
      const int64_t row = static_cast<int64_t>(r) * grid_w;
      for (int64_t at = row + c0; at <= row + c1; ++at)
        best.Offer(SquaredDistance(pixels.col(at).data(), query.data()), at);
    };
    const double z = in_cam.z();
    if (!(z > 1e-6)) {  // Not in front of the camera: every pixel.
      for (int r = 0; r < grid_h; ++r) visit(r, 0, grid_w - 1);
      best.Write(&out[static_cast<size_t>(q) * k]);
      continue;
    }
    const double u = cam.fx * in_cam.x() / z + cam.cx, v = cam.fy * in_cam.y() / z + cam.cy;
    const int cu = std::clamp(static_cast<int>(std::lround(u / stride)), 0, grid_w - 1);
    const int cv = std::clamp(static_cast<int>(std::lround(v / stride)), 0, grid_h - 1);
    const double offset = std::max(std::abs(cu * stride - u), std::abs(cv * stride - v));
    const int max_ring = std::max({cu, grid_w - 1 - cu, cv, grid_h - 1 - cv});
    for (int ring = 0; ring <= max_ring; ++ring) {
      if (ring == 0) {
        visit(cv, cu, cu);
      } else {
        visit(cv - ring, cu - ring, cu + ring);
        visit(cv + ring, cu - ring, cu + ring);
        for (int r = cv - ring + 1; r < cv + ring; ++r) {
          if (cu - ring >= 0) visit(r, cu - ring, cu - ring);
          if (cu + ring < grid_w) visit(r, cu + ring, cu + ring);
        }
      }
      if (!best.full()) continue;
      // Every pixel not visited yet is at least (ring + 1)·stride − offset pixels from (u, v)
      // along u or v, so its ray's angle θ has sin θ >= that / (f_max·rho).
      const double pixels_away = (ring + 1) * stride - offset;
      const double bound = z * pixels_away * inverse_f_rho - kSlack_m;
      if (bound > 0 && static_cast<double>(best.worst()) < bound * bound) break;
    }
    best.Write(&out[static_cast<size_t>(q) * k]);
  }
  return out;
}

// The nearest of `padded` candidates (coordinates one array each, a multiple of 8, padded with
// NaN) to each of `count` queries (xyz interleaved): its squared distance in best_distance[i] and
// its index in best_index[i] (infinity and INT32_MAX when there is none), ties to the lower index.
// Candidates are visited 8 at a time.
SYMFM6D_VECTOR_CLONES void NearestCandidates(const float* xs,
                                             const float* ys,
                                             const float* zs,
                                             const int32_t* indices,
                                             int padded,
                                             const float* queries,
                                             int count,
                                             float* best_distance,
                                             int32_t* best_index) {
  using Floats = float __attribute__((vector_size(32)));
  using Ints = int32_t __attribute__((vector_size(32)));
  constexpr float kInfinity = std::numeric_limits<float>::infinity();
  constexpr int32_t kNone = std::numeric_limits<int32_t>::max();
  for (int i = 0; i < count; ++i) {
    const float* q = queries + 3 * i;
    Floats best = {kInfinity, kInfinity, kInfinity, kInfinity,
                   kInfinity, kInfinity, kInfinity, kInfinity};
    Ints best_at = {kNone, kNone, kNone, kNone, kNone, kNone, kNone, kNone};
    for (int j = 0; j < padded; j += 8) {
      Floats x, y, z;
      Ints at;
      std::memcpy(&x, xs + j, sizeof x);
      std::memcpy(&y, ys + j, sizeof y);
      std::memcpy(&z, zs + j, sizeof z);
      std::memcpy(&at, indices + j, sizeof at);
      const Floats dx = x - q[0], dy = y - q[1], dz = z - q[2];
      const Floats d = dx * dx + dy * dy + dz * dz;  // SquaredDistance's order.
      const Ints take = (d < best) | ((d == best) & (at < best_at));
      best = take ? d : best;
      best_at = take ? at : best_at;
    }
    // Across the lanes: the least distance, then the least index among the lanes that have it,
    // each by halving (lanes 4 apart, 2 apart, 1 apart).
    const Ints swaps[3] = {
        {4, 5, 6, 7, 0, 1, 2, 3}, {2, 3, 0, 1, 6, 7, 4, 5}, {1, 0, 3, 2, 5, 4, 7, 6}};
    Floats least = best;
    for (const Ints& swap : swaps) {
      const Floats other = __builtin_shuffle(least, swap);
      least = other < least ? other : least;
    }
    Ints lowest =
        best == least ? best_at : Ints{kNone, kNone, kNone, kNone, kNone, kNone, kNone, kNone};
    for (const Ints& swap : swaps) {
      const Ints lower = __builtin_shuffle(lowest, swap);
      lowest = lower < lowest ? lower : lowest;
    }
    best_distance[i] = least[0];
    best_index[i] = lowest[0];
  }
}

// p2r of one view through a grid of the stage cloud's projections into that view (see
// BuildFusionIndices): the nearest point of `cloud` to every pixel of the stride-s grid of `map`
// (full resolution, with a camera), in raster order; `pixels` is that grid
// (map.Downsample(stride).Points()). The pixels are taken cell by cell: the points of the 3×3
// cells around a pixel's cell settle most pixels, and the rest search a wider square of cells or
// the tree. Clouds that mostly project outside the image are searched in `cloud_tree`.
std::vector<int64_t> ProjectedNearest(const XyzMap& map,
                                      int stride,
                                      const Eigen::Matrix3Xf& pixels,
                                      const Eigen::Matrix3Xf& cloud,
                                      LazyTree& cloud_tree) {
  const MapCamera& cam = *map.camera;
  const int grid_w = (map.width + stride - 1) / stride, grid_h = (map.height + stride - 1) / stride;
  const Eigen::Matrix3f cam_from_map = cam.map_from_cam_rotation.transpose();
  const Eigen::Index m = cloud.cols();
  // Cells of about two projected points each, over the image plus a margin.
  const double cell = std::max(2.0, std::sqrt(2.0 * map.width * map.height / m));
  const double margin = 0.25 * std::max(map.width, map.height);
  const int cells_x = static_cast<int>(std::ceil((map.width + 2 * margin) / cell));
  const int cells_y = static_cast<int>(std::ceil((map.height + 2 * margin) / cell));
  // The longest ray direction of the extended image.
  const double rho = LongestRay(cam, -margin, map.width + margin, -margin, map.height + margin);
  const double f_rho = std::max(cam.fx, cam.fy) * rho;
  constexpr double kSlack_m = 1e-5;  // Float rounding of the map positions, with room to spare.
  // Bucket the points by cell (counting sort); the rest (behind the camera, outside) are "far"
  // and searched in a tree of their own.
  std::vector<int32_t> cell_of(static_cast<size_t>(m), -1);
  std::vector<int32_t> far;
  std::vector<int32_t> start(static_cast<size_t>(cells_x) * cells_y + 1, 0);
  for (Eigen::Index i = 0; i < m; ++i) {
    const Eigen::Vector3f p = cam_from_map * (cloud.col(i) - cam.centre);
    if (p.z() > 1e-6f) {
      const double cu = (cam.fx * p.x() / p.z() + cam.cx + margin) / cell;
      const double cv = (cam.fy * p.y() / p.z() + cam.cy + margin) / cell;
      if (cu >= 0 && cu < cells_x && cv >= 0 && cv < cells_y) {
        const int32_t id = static_cast<int32_t>(cv) * cells_x + static_cast<int32_t>(cu);
        cell_of[static_cast<size_t>(i)] = id;
        ++start[static_cast<size_t>(id) + 1];
        continue;
      }
    }
    far.push_back(static_cast<int32_t>(i));
  }
  if (far.size() * 4 > static_cast<size_t>(m)) {  // Mostly outside this view: the tree.
    return cloud_tree->Knn(pixels, 1, KdTree::QueryOrder::kAsGiven);
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  // The points in cell order, one array per coordinate.
  const size_t gridded = static_cast<size_t>(start.back());
  std::vector<float> sorted_x(gridded), sorted_y(gridded), sorted_z(gridded);
  std::vector<int32_t> sorted_index(gridded);
  {
    std::vector<int32_t> next(start.begin(), start.end() - 1);
    for (Eigen::Index i = 0; i < m; ++i) {
      const int32_t c = cell_of[static_cast<size_t>(i)];
      if (c < 0) continue;
      const size_t at = static_cast<size_t>(next[static_cast<size_t>(c)]++);
      sorted_index[at] = static_cast<int32_t>(i);
      sorted_x[at] = cloud(0, i);
      sorted_y[at] = cloud(1, i);
      sorted_z[at] = cloud(2, i);
    }
  }
  Eigen::Matrix3Xf far_points(3, static_cast<Eigen::Index>(far.size()));
  for (size_t i = 0; i < far.size(); ++i)
    far_points.col(static_cast<Eigen::Index>(i)) = cloud.col(far[i]);
  LazyTree far_tree(far_points);
  // Every far point lies behind the camera, at least z from a pixel's position z·(x, y, 1), or
  // beyond a plane through the centre and a border of the extended image (u = −margin, W + margin,
  // v = −margin, H + margin), at least z·|x − x_b| / sqrt(1 + x_b²) from it for the plane x = x_b
  // (normalised coordinates). far_u[c] and far_v[r]: those distances per metre of depth.
  auto plane = [](double x, double border) {
    return std::abs(x - border) / std::sqrt(1 + border * border);
  };
  std::vector<double> far_u(static_cast<size_t>(grid_w)), far_v(static_cast<size_t>(grid_h));
  for (int c = 0; c < grid_w; ++c) {
    const double x = (c * stride - cam.cx) / cam.fx;
    far_u[static_cast<size_t>(c)] = std::min({1.0, plane(x, (-margin - cam.cx) / cam.fx),
                                              plane(x, (map.width + margin - cam.cx) / cam.fx)});
  }
  for (int r = 0; r < grid_h; ++r) {
    const double y = (r * stride - cam.cy) / cam.fy;
    far_v[static_cast<size_t>(r)] = std::min(plane(y, (-margin - cam.cy) / cam.fy),
                                             plane(y, (map.height + margin - cam.cy) / cam.fy));
  }
  // The grid columns (rows) whose pixels lie in cell column (row) x: first_col[x] to
  // first_col[x + 1] − 1.
  auto first_pixels = [&](int cells, int pixels_across) {
    std::vector<int> first(static_cast<size_t>(cells) + 1, pixels_across);
    for (int p = pixels_across - 1; p >= 0; --p) {
      first[static_cast<size_t>(static_cast<int>((p * stride + margin) / cell))] = p;
    }
    for (int x = cells - 1; x >= 0; --x) {
      first[static_cast<size_t>(x)] =
          std::min(first[static_cast<size_t>(x)], first[static_cast<size_t>(x) + 1]);
    }
    return first;
  };
  const std::vector<int> first_col = first_pixels(cells_x, grid_w);
  const std::vector<int> first_row = first_pixels(cells_y, grid_h);

  // Every pixel's depth along the camera axis (its position is z·(x, y, 1) in the camera).
  const Eigen::Index num_pixels = pixels.cols();
  const Eigen::RowVector3f depth_axis = cam_from_map.row(2);
  const float centre_depth = depth_axis.dot(cam.centre);
  std::vector<float> depth(static_cast<size_t>(num_pixels));
  for (Eigen::Index p = 0; p < num_pixels; ++p) {
    depth[static_cast<size_t>(p)] = depth_axis.dot(pixels.col(p)) - centre_depth;
  }
  std::vector<int64_t> out(static_cast<size_t>(num_pixels));
  // Pixels at the camera centre (no depth) all have the same position: one search.
  Eigen::Vector3f last_fallback =
      Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  int64_t last_fallback_index = -1;
  auto behind = [&](size_t pixel) {
    const float* x = pixels.col(static_cast<Eigen::Index>(pixel)).data();
    const Eigen::Map<const Eigen::Vector3f> query(x);
    if (query != last_fallback) {
      last_fallback = query;
      float nearest = std::numeric_limits<float>::max();
      for (Eigen::Index i = 0; i < m; ++i) {  // One query: no tree needed.
        const float d = SquaredDistance(cloud.col(i).data(), x);
        if (d < nearest) nearest = d, last_fallback_index = i;
      }
    }
    out[pixel] = last_fallback_index;
  };
  // The candidates of a block of cells: their points, one array per coordinate, padded with NaN
  // to a multiple of 8.
  struct Candidates {
    std::vector<float> x, y, z;
    std::vector<int32_t> index;
    size_t size = 0;
  } candidates;
  auto gather = [&](int x0, int x1, int y0, int y1) {
    x0 = std::max(x0, 0);
    x1 = std::min(x1, cells_x - 1);
    y0 = std::max(y0, 0);
    y1 = std::min(y1, cells_y - 1);
    size_t total = 0;
    for (int y = y0; y <= y1; ++y) {
      const size_t row = static_cast<size_t>(y) * cells_x;
      total += static_cast<size_t>(start[row + x1 + 1] - start[row + x0]);
    }
    const size_t padded = (total + 7) / 8 * 8;
    if (candidates.x.size() < padded) {
      for (auto* v : {&candidates.x, &candidates.y, &candidates.z}) v->resize(padded);
      candidates.index.resize(padded);
    }
    size_t at = 0;
    for (int y = y0; y <= y1; ++y) {
      const size_t row = static_cast<size_t>(y) * cells_x;
      const auto begin = static_cast<size_t>(start[row + x0]);
      const auto n = static_cast<size_t>(start[row + x1 + 1]) - begin;
      if (n == 0) continue;
      std::copy_n(&sorted_x[begin], n, &candidates.x[at]);
      std::copy_n(&sorted_y[begin], n, &candidates.y[at]);
      std::copy_n(&sorted_z[begin], n, &candidates.z[at]);
      std::copy_n(&sorted_index[begin], n, &candidates.index[at]);
      at += n;
    }
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (; at < padded; ++at) {
      candidates.x[at] = candidates.y[at] = candidates.z[at] = nan;
      candidates.index[at] = std::numeric_limits<int32_t>::max();
    }
    candidates.size = padded;
  };
  // The block's pixels in front of the camera: grid index, position (xyz interleaved), the best
  // candidate found.
  std::vector<size_t> block_pixels, pending_pixels;
  std::vector<float> block_queries, pending_queries, block_best;
  std::vector<int32_t> block_best_index;
  auto search = [&](const std::vector<float>& queries, size_t count) {
    block_best.resize(count);
    block_best_index.resize(count);
    NearestCandidates(candidates.x.data(), candidates.y.data(), candidates.z.data(),
                      candidates.index.data(), static_cast<int>(candidates.size), queries.data(),
                      static_cast<int>(count), block_best.data(), block_best_index.data());
  };
  // The last step of a pixel: `settled` when no gridded point can beat the best (a point of
  // `cloud`, or −1), else searched in the tree of every point within the best distance; far
  // points are ruled out by the far bound or searched in their tree.
  auto finish = [&](size_t pixel, float best, int64_t best_index, bool settled) {
    const int r = static_cast<int>(pixel / static_cast<size_t>(grid_w));
    const int c = static_cast<int>(pixel % static_cast<size_t>(grid_w));
    const float* x = pixels.col(static_cast<Eigen::Index>(pixel)).data();
    const Eigen::Map<const Eigen::Vector3f> query(x);
    const double z = depth[pixel];
    const float within = best_index >= 0 ? best * (1 + 1e-6f) + 1e-12f : best;
    const double far_bound =
        z * std::min(far_u[static_cast<size_t>(c)], far_v[static_cast<size_t>(r)]) - kSlack_m;
    const bool far_needed =
        !far.empty() && !(far_bound > 0 && static_cast<double>(best) < far_bound * far_bound);
    const int64_t other = settled ? (far_needed ? far_tree->NearestWithin(query, within) : -1)
                                  : cloud_tree->NearestWithin(query, within);
    if (other >= 0) {
      const int64_t index = settled ? far[static_cast<size_t>(other)] : other;
      const float d = SquaredDistance(cloud.col(index).data(), x);
      if (d < best || (d == best && index < best_index)) best = d, best_index = index;
    }
    out[pixel] = best_index;
  };
  // Whether nothing outside the cells within `reach` (cells) of the pixel's own cell (cx, cy)
  // can beat `best`: a point whose projection lies at least Δ pixels from the pixel's along u or
  // v is at least z·Δ / (f_max·rho) from its position (see BuildFusionIndices), and those cells
  // reach at least reach·cell + edge pixels from the pixel's.
  auto settles = [&](size_t pixel, int cx, int cy, int reach, float best) {
    const double u = static_cast<double>(pixel % static_cast<size_t>(grid_w)) * stride + margin;
    const double v = static_cast<double>(pixel / static_cast<size_t>(grid_w)) * stride + margin;
    const double edge =
        std::min({u - cx * cell, (cx + 1) * cell - u, v - cy * cell, (cy + 1) * cell - v});
    const double bound = depth[pixel] * (reach * cell + edge) / f_rho - kSlack_m;
    return best < std::numeric_limits<float>::infinity() && bound > 0 &&
           static_cast<double>(best) < bound * bound;
  };
  for (int cy = 0; cy < cells_y; ++cy) {
    const int r0 = first_row[static_cast<size_t>(cy)], r1 = first_row[static_cast<size_t>(cy) + 1];
    if (r0 == r1) continue;
    for (int cx = 0; cx < cells_x; ++cx) {
      const int c0 = first_col[static_cast<size_t>(cx)];
      const int c1 = first_col[static_cast<size_t>(cx) + 1];
      if (c0 == c1) continue;
      block_pixels.clear();
      block_queries.clear();
      for (int r = r0; r < r1; ++r) {
        for (int c = c0; c < c1; ++c) {
          const size_t pixel = static_cast<size_t>(r) * grid_w + c;
          if (!(depth[pixel] > 1e-6f)) {
            behind(pixel);
            continue;
          }
          block_pixels.push_back(pixel);
          const float* x = pixels.col(static_cast<Eigen::Index>(pixel)).data();
          block_queries.insert(block_queries.end(), x, x + 3);
        }
      }
      if (block_pixels.empty()) continue;
      // The 3×3 cells around the block's settle most of its pixels.
      gather(cx - 1, cx + 1, cy - 1, cy + 1);
      search(block_queries, block_pixels.size());
      pending_pixels.clear();
      pending_queries.clear();
      for (size_t i = 0; i < block_pixels.size(); ++i) {
        const size_t pixel = block_pixels[i];
        if (settles(pixel, cx, cy, 1, block_best[i])) {
          finish(pixel, block_best[i], block_best_index[i], true);
        } else {
          pending_pixels.push_back(pixel);
          pending_queries.insert(pending_queries.end(), &block_queries[3 * i],
                                 &block_queries[3 * i] + 3);
        }
      }
      if (pending_pixels.empty()) continue;
      // The rest: the 5×5 cells around, then the tree.
      gather(cx - 2, cx + 2, cy - 2, cy + 2);
      search(pending_queries, pending_pixels.size());
      for (size_t i = 0; i < pending_pixels.size(); ++i) {
        const float best = block_best[i];
        finish(pending_pixels[i], best,
               best < std::numeric_limits<float>::infinity() ? block_best_index[i] : -1,
               settles(pending_pixels[i], cx, cy, 2, best));
      }
    }
  }
  return out;
}

// r2p of one stage: `cloud` is the view-major stage cloud.
std::vector<std::vector<int64_t>> StageR2p(const Eigen::Matrix3Xf& cloud,
                                           PixelTrees* trees,
                                           size_t views,
                                           int stride,
                                           int pixels_per_point) {
  SYMFM6D_CHECK(cloud.cols() % static_cast<Eigen::Index>(views) == 0,
                "BuildFusionIndices: ", cloud.cols(), " stage points for ", views, " views");
  const Eigen::Index per_view = cloud.cols() / static_cast<Eigen::Index>(views);
  std::vector<std::vector<int64_t>> r2p;
  for (size_t v = 0; v < views; ++v) {
    const Eigen::Matrix3Xf view_points =
        cloud.middleCols(static_cast<Eigen::Index>(v) * per_view, per_view);
    if (trees->map(v).camera) {
      r2p.push_back(WindowKnn(trees->map(v), stride, trees->Pixels(v, stride), view_points,
                              pixels_per_point));
    } else {
      r2p.push_back(trees->Get(v, stride).tree->Knn(view_points, pixels_per_point));
    }
  }
  return r2p;
}

// p2r of every stage. The stride-s grid is every (s/s')-th row and column of the stride-s' grid
// when s' divides s, so a cloud used by several stages is searched once per view, at the finest
// stride that divides the others, and the coarser p2r are picked from it.
class StageP2r {
 public:
  /// Every (cloud, stride) the stages will ask for.
  StageP2r(PixelTrees* trees, std::vector<std::pair<const Eigen::Matrix3Xf*, int>> stages)
      : trees_(trees), stages_(std::move(stages)) {
    for (const auto& [cloud, stride] : stages_) ++uses_[{cloud, Finest(*cloud, stride)}];
  }

  /// p2r of every view for the stage `cloud` at `stride`; `cloud_tree` is the (lazy) tree of
  /// `cloud`.
  std::vector<std::vector<int64_t>> Get(const Eigen::Matrix3Xf& cloud,
                                        LazyTree& cloud_tree,
                                        int stride) {
    const int finest = Finest(cloud, stride);
    const std::pair<const Eigen::Matrix3Xf*, int> key = {&cloud, finest};
    auto& searched = searched_[key];
    if (searched.empty()) {
      for (size_t v = 0; v < trees_->size(); ++v) {
        const XyzMap& map = trees_->map(v);
        searched.push_back(
            map.camera
                ? ProjectedNearest(map, finest, trees_->Pixels(v, finest), cloud, cloud_tree)
                : cloud_tree->Knn(trees_->Pixels(v, finest), 1, KdTree::QueryOrder::kAsGiven));
      }
    }
    const bool last_use = --uses_[key] == 0;
    std::vector<std::vector<int64_t>> out;
    if (finest == stride) {
      out = last_use ? std::move(searched) : searched;
    } else {
      const int step = stride / finest;
      for (size_t v = 0; v < trees_->size(); ++v) {
        const XyzMap& map = trees_->map(v);
        const int fine_w = (map.width + finest - 1) / finest;
        const int grid_w = (map.width + stride - 1) / stride;
        const int grid_h = (map.height + stride - 1) / stride;
        std::vector<int64_t>& picked = out.emplace_back(static_cast<size_t>(grid_w) * grid_h);
        for (int r = 0; r < grid_h; ++r) {
          for (int c = 0; c < grid_w; ++c) {
            picked[static_cast<size_t>(r) * grid_w + c] =
                searched[v][static_cast<size_t>(r) * step * fine_w + static_cast<size_t>(c) * step];
          }
        }
      }
    }
    if (last_use) searched_.erase(key);
    return out;
  }

 private:
  int Finest(const Eigen::Matrix3Xf& cloud, int stride) const {
    int finest = stride;
    for (const auto& [other, other_stride] : stages_) {
      if (other == &cloud && stride % other_stride == 0) finest = std::min(finest, other_stride);
    }
    return finest;
  }

  PixelTrees* trees_;
  std::vector<std::pair<const Eigen::Matrix3Xf*, int>> stages_;
  std::map<std::pair<const Eigen::Matrix3Xf*, int>, int> uses_;
  std::map<std::pair<const Eigen::Matrix3Xf*, int>, std::vector<std::vector<int64_t>>> searched_;
};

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
  // Encoder stage i uses the kept points of layer i, decoder stage j the cloud of layer
  // layers − 1 − j: encoder stage i and decoder stage layers − 2 − i share the cloud xyz[i + 1].
  std::vector<std::pair<const Eigen::Matrix3Xf*, int>> stages;
  for (int i = 0; i < layers; ++i)
    stages.emplace_back(&pyramid.Kept(i), options.encoder_strides[i]);
  for (size_t j = 0; j < options.decoder_strides.size(); ++j) {
    stages.emplace_back(&pyramid.xyz[layers - 1 - j], options.decoder_strides[j]);
  }
  StageP2r p2r(&trees, stages);
  std::map<const Eigen::Matrix3Xf*, std::unique_ptr<LazyTree>> cloud_trees;
  FusionIndices out;
  for (size_t s = 0; s < stages.size(); ++s) {
    const auto& [cloud, stride] = stages[s];
    std::unique_ptr<LazyTree>& tree = cloud_trees[cloud];
    if (!tree) tree = std::make_unique<LazyTree>(*cloud);
    StageFusionIndices stage;
    stage.r2p = StageR2p(*cloud, &trees, maps.size(), stride, options.pixels_per_point);
    stage.p2r = p2r.Get(*cloud, *tree, stride);
    (s < static_cast<size_t>(layers) ? out.encoder : out.decoder).push_back(std::move(stage));
  }
  return out;
}

}  // namespace symfm6d::preprocess
