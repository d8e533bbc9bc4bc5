// Neighbour indices the network consumes (docs/method.md §1.2-§1.4, §2): k-nearest-neighbour
// search, the RandLA-Net point pyramid, and the pixel↔point indices of the fusion stages, for one
// view or several views fused in view 0's camera frame. All clouds are 3×N float32, metres, in
// view 0's frame; index arrays are row-major int64 (the dtype the network's gathers take).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace symfm6d::preprocess {

/// A k-d tree over a fixed 3×N cloud (our own, for the preprocessing's many small searches): exact
/// search, with the squared distances summed as nanoflann (the references' search) sums them, so
/// that both rank neighbours alike.
class KdTree {
 public:
  /// `points` must stay alive and unchanged while the tree is used. N >= 1.
  explicit KdTree(const Eigen::Matrix3Xf& points);
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;

  int64_t size() const;
  /// How Knn visits the queries (the result is the same either way).
  enum class QueryOrder {
    kSpatial,  ///< Sorted along a Morton curve first (queries in no particular order); the
               ///< tree's own cloud in the tree's order.
    kAsGiven,  ///< Already coherent, e.g. the pixels of an XYZ map in raster order.
  };
  /// Indices of the k nearest points to every query, nearest first, ties to the lower index:
  /// row-major [M × k], the same in every query order. Each search starts from the previous
  /// query's neighbours, whose distances bound it, which prunes most of the tree. Throws when k
  /// is not in [1, N].
  std::vector<int64_t> Knn(const Eigen::Matrix3Xf& queries,
                           int k,
                           QueryOrder order = QueryOrder::kSpatial) const;
  /// The nearest point to `query` (ties to the lower index) among those nearer than
  /// sqrt(max_squared_distance), or −1 when there is none (a search that starts from that bound).
  int64_t NearestWithin(const Eigen::Vector3f& query, float max_squared_distance) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The k nearest points of `cloud` to each of its own points, nearest first, ties to the lower
/// index: the same indices as KdTree(cloud).Knn(cloud, k), found faster through grids of cubes
/// (self_knn.cc). Throws when k is not in [1, N].
std::vector<int64_t> SelfKnn(const Eigen::Matrix3Xf& cloud, int k);

/// Convenience: KdTree(support).Knn(queries, k).
std::vector<int64_t> KnnSearch(const Eigen::Matrix3Xf& support,
                               const Eigen::Matrix3Xf& queries,
                               int k);

struct PyramidOptions {
  int num_layers = 4;    ///< RandLA-Net encoder layers.
  int sub_sampling = 4;  ///< Points kept per layer: N / sub_sampling.
  int knn = 16;          ///< Neighbours of every point (k_n).
  /// Single view: the first N/4 points of the (shuffled) cloud are kept. Multi-view: every 4th
  /// point (stride), which keeps N/4 of every view of a view-major cloud.
  bool stride_sub_sampling = false;
  void Check() const;
};

/// The RandLA-Net pyramid of a shuffled cloud (the reference's cld_* tensors).
struct PointPyramid {
  std::vector<Eigen::Matrix3Xf> xyz;             ///< cld_xyz{i}: layer i's cloud, N_i points.
  std::vector<std::vector<int64_t>> neighbours;  ///< cld_nei_idx{i}: [N_i × k] within layer i.
  std::vector<std::vector<int64_t>>
      pool;  ///< cld_sub_idx{i}: [N_i/4 × k] neighbours (in layer i) of the kept points.
  std::vector<std::vector<int64_t>> upsample;  ///< cld_interp_idx{i}: [N_i × 1] nearest kept point.
  Eigen::Matrix3Xf last_sub;                   ///< The kept points of the last layer (no cld_xyz).
  /// The kept points of layer i: xyz[i + 1], or last_sub for the last layer.
  const Eigen::Matrix3Xf& Kept(int layer) const;
};

/// Builds the pyramid of `cloud` (3×N). Throws when a layer would have fewer than knn points or
/// N is not divisible as the sub-sampling needs (N must be a multiple of sub_sampling^num_layers,
/// and, for stride sub-sampling, of views·sub_sampling^num_layers so that views stay separate).
PointPyramid BuildPointPyramid(const Eigen::Matrix3Xf& cloud, const PyramidOptions& options = {});

/// The camera that saw an XYZ map: every map pixel (u, v) lies on the ray from `centre` through
/// that pixel of `intrinsics` (missing pixels at the centre itself), in the map's frame.
struct MapCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< Intrinsics of the full-resolution map, pixels.
  Eigen::Matrix3f map_from_cam_rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  ///< The camera centre in the map's frame.
};

/// An H×W×3 XYZ map (row-major, xyz interleaved, metres) of one view.
struct XyzMap {
  int width = 0, height = 0;
  std::vector<float> xyz;
  /// When set, the pixel neighbours of points (r2p) are found by an exact search over image
  /// windows instead of a k-d tree of the map's pixels (same distances; see BuildFusionIndices).
  /// Kept by Downsample.
  std::optional<MapCamera> camera;
  /// The map picked at pixels (s·r, s·c): the top-left pixel of every s×s block, no averaging,
  /// size ceil(H/s) × ceil(W/s), as the reference's xyz map down-sampling.
  XyzMap Downsample(int stride) const;
  /// All pixels as a 3×(H·W) cloud, row-major pixel order.
  Eigen::Matrix3Xf Points() const;
};

struct FusionOptions {
  int pixels_per_point = 16;                        ///< Pixel→point neighbours (r2p).
  std::vector<int> encoder_strides = {4, 8, 8, 8};  ///< Image stride of each encoder stage.
  std::vector<int> decoder_strides = {4, 2, 2};     ///< Image stride of each decoder stage.
  void Check(int num_layers) const;
};

/// Pixel↔point indices of one stage for every view v:
///   r2p[v]: [n_v × 16] for the points of view v (a contiguous block of the stage cloud), the 16
///           nearest pixels of view v's stage XYZ map (indices into that map);
///   p2r[v]: [h·w × 1] for every pixel of view v's stage map, the nearest point of the whole
///           multi-view stage cloud (indices into the stage cloud).
struct StageFusionIndices {
  std::vector<std::vector<int64_t>> r2p;
  std::vector<std::vector<int64_t>> p2r;
};

struct FusionIndices {
  std::vector<StageFusionIndices> encoder;  ///< r2p_ds_nei_idx{i}, p2r_ds_nei_idx{i}.
  std::vector<StageFusionIndices> decoder;  ///< r2p_up_nei_idx{j}, p2r_up_nei_idx{j}.
};

/// The fusion indices of a pyramid built from a view-major cloud of `maps.size()` views with the
/// same number of points each. r2p of a map with a camera comes from a window search on the
/// stride-s pixel grid around the point's projection: a pixel whose ray makes the angle θ with
/// the point's ray lies at least |P − centre|·sin θ from P, which bounds every pixel outside the
/// window searched so far, and the search stops once the k-th neighbour is nearer than that
/// bound (exact: the same distances as the k-d tree, ties aside). p2r searches a grid of the stage
/// cloud's projections into the view with the same kind of bound, and a k-d tree of the stage
/// cloud where that bound cannot settle a pixel. `maps` are full-resolution XYZ maps in view 0's
/// frame (pixels without depth keep the position they got from the transform, as the reference
/// does). Encoder stage i uses the kept points of layer i; decoder stage j uses cld_xyz{num_layers
/// − 1 − j}.
FusionIndices BuildFusionIndices(const PointPyramid& pyramid,
                                 const std::vector<XyzMap>& maps,
                                 const FusionOptions& options = {});

}  // namespace symfm6d::preprocess
