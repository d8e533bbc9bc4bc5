#include "symfm6d/geometry/mean_shift.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace symfm6d::geometry {

void MeanShiftOptions::Check() const {
  SYMFM6D_CHECK(bandwidth > 0 && std::isfinite(bandwidth),
                "MeanShiftOptions.bandwidth must be > 0, got ", bandwidth);
  SYMFM6D_CHECK(max_iterations >= 1, "MeanShiftOptions.max_iterations must be >= 1");
  SYMFM6D_CHECK(tolerance_factor > 0, "MeanShiftOptions.tolerance_factor must be > 0");
  SYMFM6D_CHECK(bin_size_factor > 0 && bin_size_factor <= 1,
                "MeanShiftOptions.bin_size_factor must be in (0, 1], got ", bin_size_factor);
  SYMFM6D_CHECK(seed_cell_factor >= bin_size_factor,
                "MeanShiftOptions.seed_cell_factor must be >= bin_size_factor");
  SYMFM6D_CHECK(kernel_cutoff >= 2, "MeanShiftOptions.kernel_cutoff must be >= 2, got ",
                kernel_cutoff);
  SYMFM6D_CHECK(merge_factor > 0 && merge_factor <= 1,
                "MeanShiftOptions.merge_factor must be in (0, 1]");
  SYMFM6D_CHECK(max_refined_modes >= 0, "MeanShiftOptions.max_refined_modes must be >= 0");
  SYMFM6D_CHECK(light_seed_fraction >= 0 && light_seed_fraction < 1,
                "MeanShiftOptions.light_seed_fraction must be in [0, 1)");
}

namespace {

// Weighted points in structure-of-arrays form, for vectorised kernel sums.
struct WeightedPoints {
  Eigen::ArrayXf x, y, z, w;
  Eigen::Index size() const { return x.size(); }
};

// One mean-shift step of `at` over `points`; returns false when no point is within the cutoff.
bool ShiftStep(const WeightedPoints& points,
               float neg_half_inv_h2,
               float cutoff2,
               Eigen::Vector3f* at) {
  const Eigen::ArrayXf dx = points.x - (*at)(0), dy = points.y - (*at)(1), dz = points.z - (*at)(2);
  const Eigen::ArrayXf d2 = dx.square() + dy.square() + dz.square();
  const Eigen::ArrayXf k = (d2 < cutoff2).select(points.w * (d2 * neg_half_inv_h2).exp(), 0.f);
  const float sum = k.sum();
  if (!(sum > 0.f)) return false;
  *at += Eigen::Vector3f((k * dx).sum(), (k * dy).sum(), (k * dz).sum()) / sum;
  return true;
}

// Open-addressing hash from voxel keys to dense ids. Its slots live in a per-thread scratch
// buffer that is cleared by bumping a generation stamp, not by writing every slot.
class VoxelIndex {
 public:
  explicit VoxelIndex(size_t expected) : scratch_(Scratch()) {
    size_t capacity = 16;
    while (capacity < 2 * expected) capacity *= 2;
    if (scratch_.keys.size() < capacity) {
      scratch_.keys.assign(capacity, 0);
      scratch_.ids.assign(capacity, 0);
      scratch_.stamps.assign(capacity, 0);
      scratch_.generation = 0;
    }
    if (++scratch_.generation == 0) {  // Wrapped: clear once.
      std::fill(scratch_.stamps.begin(), scratch_.stamps.end(), 0);
      scratch_.generation = 1;
    }
    mask_ = capacity - 1;
  }
  // Returns the id of `key`, inserting it with id `next_id` if absent (then *inserted = true).
  int32_t FindOrInsert(uint64_t key, int32_t next_id, bool* inserted) {
    size_t slot = Hash(key) & mask_;
    while (true) {
      if (scratch_.stamps[slot] != scratch_.generation) {
        scratch_.stamps[slot] = scratch_.generation;
        scratch_.keys[slot] = key;
        scratch_.ids[slot] = next_id;
        *inserted = true;
        return next_id;
      }
      if (scratch_.keys[slot] == key) {
        *inserted = false;
        return scratch_.ids[slot];
      }
      slot = (slot + 1) & mask_;
    }
  }

 private:
  struct Buffers {
    std::vector<uint64_t> keys;
    std::vector<int32_t> ids;
    std::vector<uint32_t> stamps;
    uint32_t generation = 0;
  };
  static Buffers& Scratch() {
    thread_local Buffers buffers;
    return buffers;
  }
  static size_t Hash(uint64_t key) {
    key ^= key >> 33;
    key *= 0xff51afd7ed558ccdull;
    key ^= key >> 33;
    return static_cast<size_t>(key);
  }
  Buffers& scratch_;
  size_t mask_ = 0;
};

uint64_t VoxelKey(float x, float y, float z, float inv_edge) {
  // Shifting by 2^20 cells makes the truncation a floor for every coordinate within range.
  auto cell = [inv_edge](float v) {
    const double c = static_cast<double>(v) * inv_edge + static_cast<double>(1ll << 20);
    return static_cast<uint64_t>(std::clamp(c, 0.0, static_cast<double>((1ll << 21) - 1)));
  };
  return (cell(x) << 42) | (cell(y) << 21) | cell(z);
}

// Bins columns of `points` (with weights) into voxels; returns weighted centroids and per-input
// voxel ids.
WeightedPoints BinPoints(const Eigen::Ref<const Eigen::ArrayXf>& px,
                         const Eigen::Ref<const Eigen::ArrayXf>& py,
                         const Eigen::Ref<const Eigen::ArrayXf>& pz,
                         const Eigen::Ref<const Eigen::ArrayXf>& pw,
                         float edge,
                         std::vector<int32_t>* voxel_of_input) {
  const Eigen::Index n = px.size();
  VoxelIndex index(static_cast<size_t>(n));
  voxel_of_input->resize(n);
  WeightedPoints out;
  out.x.resize(n);
  out.y.resize(n);
  out.z.resize(n);
  out.w.resize(n);
  int32_t count = 0;
  const float inv_edge = 1.f / edge;
  for (Eigen::Index i = 0; i < n; ++i) {
    bool inserted = false;
    const int32_t id =
        index.FindOrInsert(VoxelKey(px(i), py(i), pz(i), inv_edge), count, &inserted);
    if (inserted) {
      out.x(id) = out.y(id) = out.z(id) = out.w(id) = 0.f;
      ++count;
    }
    out.x(id) += pw(i) * px(i);
    out.y(id) += pw(i) * py(i);
    out.z(id) += pw(i) * pz(i);
    out.w(id) += pw(i);
    (*voxel_of_input)[i] = id;
  }
  out.x.conservativeResize(count);
  out.y.conservativeResize(count);
  out.z.conservativeResize(count);
  out.w.conservativeResize(count);
  out.x /= out.w;
  out.y /= out.w;
  out.z /= out.w;
  return out;
}

// The points within `radius` of `centre`.
WeightedPoints Within(const WeightedPoints& points, const Eigen::Vector3f& centre, float radius) {
  const Eigen::ArrayXf d2 = (points.x - centre(0)).square() + (points.y - centre(1)).square() +
                            (points.z - centre(2)).square();
  const float r2 = radius * radius;
  const Eigen::Index count = (d2 < r2).count();
  WeightedPoints out;
  out.x.resize(count);
  out.y.resize(count);
  out.z.resize(count);
  out.w.resize(count);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < points.size(); ++i) {
    if (d2(i) >= r2) continue;
    out.x(k) = points.x(i);
    out.y(k) = points.y(i);
    out.z(k) = points.z(i);
    out.w(k) = points.w(i);
    ++k;
  }
  return out;
}

void SortModesBySupport(std::vector<MeanShiftMode>* modes) {
  std::stable_sort(
      modes->begin(), modes->end(),
      [](const MeanShiftMode& a, const MeanShiftMode& b) { return a.support() > b.support(); });
}

}  // namespace

MeanShiftResult MeanShift(const Eigen::Matrix3Xf& votes, const MeanShiftOptions& options) {
  options.Check();
  SYMFM6D_CHECK_FINITE(votes, "MeanShift: votes");
  MeanShiftResult result;
  const Eigen::Index n = votes.cols();
  if (n == 0) return result;

  const float h = static_cast<float>(options.bandwidth);
  const float neg_half_inv_h2 = -0.5f / (h * h);
  const float cutoff2 = static_cast<float>(options.kernel_cutoff * options.kernel_cutoff) * h * h;
  const float tolerance = static_cast<float>(options.tolerance_factor) * h;
  const float merge2 = static_cast<float>(options.merge_factor * options.merge_factor) * h * h;

  // 1. Fine bins of the votes, then coarse seed cells of the bins.
  const Eigen::ArrayXf ones = Eigen::ArrayXf::Ones(n);
  std::vector<int32_t> bin_of_vote, seed_of_bin;
  const WeightedPoints bins =
      BinPoints(votes.row(0).transpose().array(), votes.row(1).transpose().array(),
                votes.row(2).transpose().array(), ones,
                static_cast<float>(options.bin_size_factor) * h, &bin_of_vote);
  const WeightedPoints seeds =
      BinPoints(bins.x, bins.y, bins.z, bins.w, static_cast<float>(options.seed_cell_factor) * h,
                &seed_of_bin);

  // 2. Shift seeds in order of decreasing mass; a seed that comes within merge distance of a
  //    converged mode joins it.
  std::vector<int32_t> order(seeds.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return seeds.w(a) > seeds.w(b); });
  std::vector<Eigen::Vector3f> mode_positions;
  std::vector<int32_t> mode_of_seed(seeds.size(), -1);
  // Each seed works on the bins within reach: the cutoff plus a margin it may travel before the
  // subset is gathered again.
  const float margin = 2.f * h;
  const float reach = static_cast<float>(options.kernel_cutoff) * h + margin;
  const float light_mass = static_cast<float>(options.light_seed_fraction) * static_cast<float>(n);
  std::vector<int32_t> light_seeds;
  for (const int32_t s : order) {
    if (seeds.w(s) < light_mass) {
      light_seeds.push_back(s);
      continue;
    }
    Eigen::Vector3f at(seeds.x(s), seeds.y(s), seeds.z(s));
    const int max_iterations = options.max_iterations;
    Eigen::Vector3f subset_centre = at;
    WeightedPoints nearby = Within(bins, at, reach);
    int32_t joined = -1;
    for (int it = 0; it < max_iterations && joined < 0; ++it) {
      for (size_t m = 0; m < mode_positions.size(); ++m) {
        if ((mode_positions[m] - at).squaredNorm() < merge2) {
          joined = static_cast<int32_t>(m);
          break;
        }
      }
      if (joined >= 0) break;
      if ((at - subset_centre).norm() > margin) {
        subset_centre = at;
        nearby = Within(bins, at, reach);
      }
      const Eigen::Vector3f before = at;
      ++result.iterations;
      if (!ShiftStep(nearby, neg_half_inv_h2, cutoff2, &at)) break;
      if ((at - before).norm() < tolerance) break;
      if (it + 1 == options.max_iterations) result.converged = false;
    }
    if (joined < 0) {
      for (size_t m = 0; m < mode_positions.size(); ++m) {
        if ((mode_positions[m] - at).squaredNorm() < merge2) joined = static_cast<int32_t>(m);
      }
    }
    if (joined < 0) {
      joined = static_cast<int32_t>(mode_positions.size());
      mode_positions.push_back(at);
    }
    mode_of_seed[s] = joined;
  }
  // Light seeds: the mass each heavy mode puts on the seed through the kernel (its votes as a
  // point mass) against the seed's own mass.
  std::vector<float> mode_mass(mode_positions.size(), 0.f);
  for (size_t s = 0; s < mode_of_seed.size(); ++s) {
    if (mode_of_seed[s] >= 0) mode_mass[mode_of_seed[s]] += seeds.w(static_cast<Eigen::Index>(s));
  }
  const size_t heavy_modes = mode_positions.size();
  for (const int32_t s : light_seeds) {
    const Eigen::Vector3f at(seeds.x(s), seeds.y(s), seeds.z(s));
    int32_t joined = -1;
    float best_pull = seeds.w(s);
    for (size_t m = 0; m < heavy_modes; ++m) {
      const float d2 = (mode_positions[m] - at).squaredNorm();
      if (d2 >= cutoff2) continue;
      const float pull = mode_mass[m] * std::exp(d2 * neg_half_inv_h2);
      if (pull > best_pull) {
        best_pull = pull;
        joined = static_cast<int32_t>(m);
      }
    }
    // Seed cells are at least a cell apart, so stray seeds stay modes of their own.
    if (joined < 0) {
      joined = static_cast<int32_t>(mode_positions.size());
      mode_positions.push_back(at);
    }
    mode_of_seed[s] = joined;
  }

  // 3. Inliers through the seed each vote's bin belongs to.
  std::vector<MeanShiftMode> modes(mode_positions.size());
  std::vector<int32_t> mode_of_vote(n);
  std::vector<int32_t> counts(modes.size(), 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    mode_of_vote[i] = mode_of_seed[seed_of_bin[bin_of_vote[i]]];
    ++counts[mode_of_vote[i]];
  }
  for (size_t m = 0; m < modes.size(); ++m) {
    modes[m].position = mode_positions[m];
    modes[m].inliers.reserve(counts[m]);
  }
  for (Eigen::Index i = 0; i < n; ++i)
    modes[mode_of_vote[i]].inliers.push_back(static_cast<int32_t>(i));
  SortModesBySupport(&modes);

  // 4. Refine the strongest modes over the raw votes within reach (removes the binning error).
  //    Modes of stray votes keep their binned position.
  WeightedPoints raw;
  raw.x = votes.row(0).transpose().array();
  raw.y = votes.row(1).transpose().array();
  raw.z = votes.row(2).transpose().array();
  raw.w = ones;
  const int refined = std::min<int>(options.max_refined_modes, static_cast<int>(modes.size()));
  for (int m = 0; m < refined; ++m) {
    if (static_cast<float>(modes[m].support()) < light_mass && m > 0) break;
    Eigen::Vector3f at = modes[m].position;
    Eigen::Vector3f subset_centre = at;
    WeightedPoints nearby = Within(raw, at, reach);
    for (int it = 0; it < options.max_iterations; ++it) {
      if ((at - subset_centre).norm() > margin) {
        subset_centre = at;
        nearby = Within(raw, at, reach);
      }
      const Eigen::Vector3f before = at;
      ++result.iterations;
      if (!ShiftStep(nearby, neg_half_inv_h2, cutoff2, &at)) break;
      if ((at - before).norm() < tolerance) break;
    }
    modes[m].position = at;
  }
  result.modes = std::move(modes);
  return result;
}

MeanShiftResult MeanShiftExact(const Eigen::Matrix3Xf& votes, const MeanShiftOptions& options) {
  options.Check();
  SYMFM6D_CHECK_FINITE(votes, "MeanShiftExact: votes");
  MeanShiftResult result;
  const Eigen::Index n = votes.cols();
  if (n == 0) return result;
  const float h = static_cast<float>(options.bandwidth);
  const float neg_half_inv_h2 = -0.5f / (h * h);
  const float tolerance = static_cast<float>(options.tolerance_factor) * h;

  WeightedPoints data;
  data.x = votes.row(0).transpose().array();
  data.y = votes.row(1).transpose().array();
  data.z = votes.row(2).transpose().array();
  data.w = Eigen::ArrayXf::Ones(n);
  Eigen::Matrix3Xf shifted = votes;
  const float no_cutoff = std::numeric_limits<float>::infinity();
  // All votes shift jointly until the largest shift is below the tolerance.
  for (int it = 0; it < options.max_iterations; ++it) {
    ++result.iterations;
    float max_shift = 0.f;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Vector3f at = shifted.col(i);
      ShiftStep(data, neg_half_inv_h2, no_cutoff, &at);
      max_shift = std::max(max_shift, (at - Eigen::Vector3f(shifted.col(i))).norm());
      shifted.col(i) = at;
    }
    if (max_shift < tolerance) break;
    if (it + 1 == options.max_iterations) result.converged = false;
  }
  // Greedy modes: the converged point with the most converged points within h, its inliers, then
  // the same among the rest.
  const float h2 = h * h;
  std::vector<bool> assigned(n, false);
  Eigen::Index remaining = n;
  while (remaining > 0) {
    Eigen::Index best = -1;
    int64_t best_count = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (assigned[i]) continue;
      int64_t count = 0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (!assigned[j] && (shifted.col(i) - shifted.col(j)).squaredNorm() < h2) ++count;
      }
      if (count > best_count) {
        best_count = count;
        best = i;
      }
    }
    MeanShiftMode mode;
    mode.position = shifted.col(best);
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!assigned[j] && (shifted.col(best) - shifted.col(j)).squaredNorm() < h2) {
        mode.inliers.push_back(static_cast<int32_t>(j));
        assigned[j] = true;
        --remaining;
      }
    }
    result.modes.push_back(std::move(mode));
  }
  SortModesBySupport(&result.modes);
  return result;
}

}  // namespace symfm6d::geometry
