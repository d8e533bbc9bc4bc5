#include "symfm6d/preprocess/neighbours.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <cmath>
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
  // Every layer's cloud stays where it is first put (no reallocation), so that the tree of the
  // kept points, built for the up-sampling indices, is the next layer's tree.
  pyramid.xyz.reserve(static_cast<size_t>(options.num_layers));
  pyramid.xyz.push_back(cloud);
  auto tree = std::make_unique<LazyTree>(pyramid.xyz[0]);
  for (int layer = 0; layer < options.num_layers; ++layer) {
    const Eigen::Matrix3Xf& current = pyramid.xyz[static_cast<size_t>(layer)];
    const Eigen::Index n = current.cols(), kept = n / options.sub_sampling;
    SYMFM6D_CHECK(n >= options.knn, "BuildPointPyramid: layer ", layer, " has ", n,
                  " points, fewer than knn = ", options.knn);
    std::vector<int64_t> neighbours = (*tree)->Knn(current, options.knn);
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
    auto kept_tree = std::make_unique<LazyTree>(kept_points);
    pyramid.upsample.push_back(NearestKept(current, kept_points, *kept_tree, neighbours, options));
    pyramid.neighbours.push_back(std::move(neighbours));
    pyramid.pool.push_back(std::move(pool));
    tree = std::move(kept_tree);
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

// p2r of one view through a grid of the stage cloud's projections into that view (see
// BuildFusionIndices): the nearest point of `cloud` to every pixel of the stride-s grid of `map`
// (full resolution, with a camera), in raster order; `pixels` is that grid
// (map.Downsample(stride).Points()). Clouds that mostly project outside the image are searched in
// `cloud_tree`.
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
  const double inverse_f_rho = 1.0 / (std::max(cam.fx, cam.fy) * rho);
  constexpr double kSlack_m = 1e-5;  // Float rounding of the map positions, with room to spare.
  constexpr int kMaxRing = 4;        // Then the tree.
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
  // The points in cell order, coordinates contiguous.
  std::vector<float> sorted_xyz(static_cast<size_t>(start.back()) * 3);
  std::vector<int32_t> sorted_index(static_cast<size_t>(start.back()));
  {
    std::vector<int32_t> next(start.begin(), start.end() - 1);
    for (Eigen::Index i = 0; i < m; ++i) {
      const int32_t c = cell_of[static_cast<size_t>(i)];
      if (c < 0) continue;
      const int32_t at = next[static_cast<size_t>(c)]++;
      sorted_index[static_cast<size_t>(at)] = static_cast<int32_t>(i);
      std::copy_n(cloud.col(i).data(), 3, &sorted_xyz[static_cast<size_t>(at) * 3]);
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
  std::vector<int64_t> out(static_cast<size_t>(grid_w) * grid_h);
  // Pixels at the camera centre (no depth) all have the same position: one search.
  Eigen::Vector3f last_fallback =
      Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  int64_t last_fallback_index = -1;
  for (int r = 0; r < grid_h; ++r) {
    for (int c = 0; c < grid_w; ++c) {
      const float* x = pixels.col(static_cast<Eigen::Index>(r) * grid_w + c).data();
      const Eigen::Map<const Eigen::Vector3f> query(x);
      const float z = (cam_from_map * (query - cam.centre)).z();
      int64_t& result = out[static_cast<size_t>(r) * grid_w + c];
      if (!(z > 1e-6f)) {
        if (query != last_fallback) {
          last_fallback = query;
          float nearest = std::numeric_limits<float>::max();
          for (Eigen::Index i = 0; i < m; ++i) {  // One query: no tree needed.
            const float d = SquaredDistance(cloud.col(i).data(), x);
            if (d < nearest) nearest = d, last_fallback_index = i;
          }
        }
        result = last_fallback_index;
        continue;
      }
      float best = std::numeric_limits<float>::max();
      int64_t best_index = -1;
      // The pixel's position in cells, and its distance to its own cell's border (pixels).
      const double u = c * stride + margin, v = r * stride + margin;
      const int cu = static_cast<int>(u / cell), cv = static_cast<int>(v / cell);
      const double edge =
          std::min({u - cu * cell, (cu + 1) * cell - u, v - cv * cell, (cv + 1) * cell - v});
      const int max_ring =
          std::min(kMaxRing, std::max({cu, cells_x - 1 - cu, cv, cells_y - 1 - cv}));
      // The cells x0..x1 of row y: one run of the sorted points.
      auto visit = [&](int y, int x0, int x1) {
        if (y < 0 || y >= cells_y) return;
        x0 = std::max(x0, 0);
        x1 = std::min(x1, cells_x - 1);
        if (x0 > x1) return;
        const size_t row = static_cast<size_t>(y) * cells_x;
        const int32_t end = start[row + x1 + 1];
        for (int32_t at = start[row + x0]; at < end; ++at) {
          const float d = SquaredDistance(&sorted_xyz[static_cast<size_t>(at) * 3], x);
          if (d < best) best = d, best_index = at;
        }
      };
      bool settled = false;
      for (int ring = 0; ring <= max_ring; ++ring) {
        if (ring == 0) {
          visit(cv, cu, cu);
        } else {
          visit(cv - ring, cu - ring, cu + ring);
          visit(cv + ring, cu - ring, cu + ring);
          for (int y = cv - ring + 1; y < cv + ring; ++y) {
            visit(y, cu - ring, cu - ring);
            visit(y, cu + ring, cu + ring);
          }
        }
        // A point in a cell not visited yet projects at least ring·cell + edge pixels from the
        // pixel along u or v: its ray makes an angle θ with the pixel's with
        // sin θ >= that / (f_max·rho), so it lies at least z·sin θ from the pixel's position.
        const double bound = z * (ring * cell + edge) * inverse_f_rho - kSlack_m;
        if (best_index >= 0 && bound > 0 && static_cast<double>(best) < bound * bound) {
          settled = true;
          break;
        }
      }
      // Settled: the nearest of the gridded points; a far point may still be nearer unless the
      // far bound rules them out. Not settled within kMaxRing rings (sparse or grazing surfaces):
      // the tree of every point, searched within the best distance found so far.
      if (best_index >= 0) best_index = sorted_index[static_cast<size_t>(best_index)];
      const float within = best_index >= 0 ? best * (1 + 1e-6f) + 1e-12f : best;
      const double far_bound =
          z * std::min(far_u[static_cast<size_t>(c)], far_v[static_cast<size_t>(r)]) - kSlack_m;
      const bool far_needed =
          !far.empty() && !(far_bound > 0 && static_cast<double>(best) < far_bound * far_bound);
      const int64_t other = settled ? (far_needed ? far_tree->NearestWithin(query, within) : -1)
                                    : cloud_tree->NearestWithin(query, within);
      if (other >= 0) {
        const int64_t index = settled ? far[static_cast<size_t>(other)] : other;
        if (best_index < 0 || SquaredDistance(cloud.col(index).data(), x) < best) {
          best_index = index;
        }
      }
      result = best_index;
    }
  }
  return out;
}

// r2p and p2r of one stage: `cloud` is the view-major stage cloud.
// `cloud_tree` is the (lazy) tree of `cloud`, shared by the stages with the same cloud.
StageFusionIndices StageIndices(const Eigen::Matrix3Xf& cloud,
                                LazyTree& cloud_tree,
                                PixelTrees* trees,
                                size_t views,
                                int stride,
                                int pixels_per_point) {
  SYMFM6D_CHECK(cloud.cols() % static_cast<Eigen::Index>(views) == 0,
                "BuildFusionIndices: ", cloud.cols(), " stage points for ", views, " views");
  const Eigen::Index per_view = cloud.cols() / static_cast<Eigen::Index>(views);
  StageFusionIndices out;
  for (size_t v = 0; v < views; ++v) {
    const Eigen::Matrix3Xf view_points =
        cloud.middleCols(static_cast<Eigen::Index>(v) * per_view, per_view);
    if (trees->map(v).camera) {
      out.r2p.push_back(WindowKnn(trees->map(v), stride, trees->Pixels(v, stride), view_points,
                                  pixels_per_point));
    } else {
      out.r2p.push_back(trees->Get(v, stride).tree->Knn(view_points, pixels_per_point));
    }
    if (trees->map(v).camera) {
      out.p2r.push_back(
          ProjectedNearest(trees->map(v), stride, trees->Pixels(v, stride), cloud, cloud_tree));
    } else {
      out.p2r.push_back(cloud_tree->Knn(trees->Pixels(v, stride), 1, KdTree::QueryOrder::kAsGiven));
    }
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
  // Encoder stage i and decoder stage layers − 2 − i share the cloud xyz[i + 1].
  std::map<const Eigen::Matrix3Xf*, std::unique_ptr<LazyTree>> cloud_trees;
  auto stage = [&](const Eigen::Matrix3Xf& cloud, int stride) {
    std::unique_ptr<LazyTree>& tree = cloud_trees[&cloud];
    if (!tree) tree = std::make_unique<LazyTree>(cloud);
    return StageIndices(cloud, *tree, &trees, maps.size(), stride, options.pixels_per_point);
  };
  FusionIndices out;
  for (int i = 0; i < layers; ++i)
    out.encoder.push_back(stage(pyramid.Kept(i), options.encoder_strides[i]));
  for (size_t j = 0; j < options.decoder_strides.size(); ++j)
    out.decoder.push_back(stage(pyramid.xyz[layers - 1 - j], options.decoder_strides[j]));
  return out;
}

}  // namespace symfm6d::preprocess
