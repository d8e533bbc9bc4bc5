#include "symfm6d/mesh/symmetry_discovery.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/kdtree.h"
#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace symfm6d::mesh {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using geometry::Rigid3d;

using PointsAdaptor = geometry::PointColumnsAdaptor<double>;
using KdTree = geometry::KdTree3<double>;

constexpr int kColourNeighbours = 8;
constexpr double kColourTolerance = 60;  // BGR L2 distance that counts as a different colour.
constexpr double kOutlierSpacings = 4;   // A query this far from the surface is an outlier...
constexpr double kMaxOutliers = 0.01;    // ...and a symmetry has at most this fraction of them.
constexpr double kSameAxisRad = 1.0 * M_PI / 180;  // Group elements closer than this are equal.

Matrix3d Skew(const Vector3d& v) {
  Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

std::vector<double> TestAngles(int order, const std::vector<double>& continuous_deg) {
  std::vector<double> angles;
  if (order == 0) {
    for (const double a : continuous_deg) angles.push_back(a * M_PI / 180);
  } else {
    for (int k = 1; k < order; ++k) angles.push_back(2 * M_PI * k / order);
  }
  return angles;
}

}  // namespace

void SymmetryDiscoveryOptions::Check() const {
  SYMFM6D_CHECK(num_targets >= 100, "SymmetryDiscoveryOptions.num_targets must be >= 100");
  SYMFM6D_CHECK(num_queries >= 10, "SymmetryDiscoveryOptions.num_queries must be >= 10");
  SYMFM6D_CHECK(max_order >= 2, "SymmetryDiscoveryOptions.max_order must be >= 2");
  SYMFM6D_CHECK(!continuous_angles_deg.empty(),
                "SymmetryDiscoveryOptions.continuous_angles_deg must not be empty");
  SYMFM6D_CHECK(iterations >= 1, "SymmetryDiscoveryOptions.iterations must be >= 1");
  SYMFM6D_CHECK(refine_queries >= 10, "SymmetryDiscoveryOptions.refine_queries must be >= 10");
  SYMFM6D_CHECK(learning_rate > 0, "SymmetryDiscoveryOptions.learning_rate must be > 0");
  SYMFM6D_CHECK(accept_spacings > 0, "SymmetryDiscoveryOptions.accept_spacings must be > 0");
  SYMFM6D_CHECK(max_colour_miss >= 0 && max_colour_miss <= 1,
                "SymmetryDiscoveryOptions.max_colour_miss must be in [0, 1]");
}

// Everything runs in normalised coordinates: x_n = (x − centre) / diameter.
struct SymmetryDiscovery::Impl {
  SymmetryDiscoveryOptions options;
  Vector3d centre;
  double diameter = 1;
  double spacing_n = 0;
  Eigen::Matrix3Xd targets, queries;
  Eigen::Matrix3Xd target_colours, query_colours;  // Empty when the texture is not used.
  PointsAdaptor adaptor;
  std::unique_ptr<KdTree> tree;

  Vector3d Nearest(const Vector3d& y) const {
    uint32_t index = 0;
    double d2 = 0;
    nanoflann::KNNResultSet<double, uint32_t> result(1);
    result.init(&index, &d2);
    tree->findNeighbors(result, y.data(), nanoflann::SearchParams(32, 0.0f, false));
    return targets.col(index);
  }

  // Mean distance over angles and queries (normalised), outlier fraction and colour misses.
  void Score(const Vector3d& axis,
             const Vector3d& offset_n,
             const std::vector<double>& angles,
             bool with_colour,
             double* mean,
             double* outliers,
             double* colour_miss) const {
    double sum = 0;
    long long count = 0, far = 0, misses = 0;
    const double outlier = kOutlierSpacings * spacing_n;
    for (const double angle : angles) {
      const Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      for (Eigen::Index i = 0; i < queries.cols(); ++i) {
        const Vector3d y = R * (queries.col(i) - offset_n) + offset_n;
        const double d = (y - Nearest(y)).norm();
        sum += d;
        far += d > outlier;
        ++count;
        if (with_colour) {
          uint32_t index[kColourNeighbours];
          double d2[kColourNeighbours];
          const size_t found = tree->knnSearch(y.data(), kColourNeighbours, index, d2);
          double best = 1e9;
          for (size_t k = 0; k < found; ++k) {
            best = std::min(best, (query_colours.col(i) - target_colours.col(index[k])).norm());
          }
          misses += best > kColourTolerance;
        }
      }
    }
    *mean = sum / count;
    *outliers = static_cast<double>(far) / count;
    *colour_miss = with_colour ? static_cast<double>(misses) / count : 0.0;
  }

  AxisHypothesis Make(const Vector3d& axis, const Vector3d& offset_n, int order) const {
    AxisHypothesis h;
    h.axis = axis.normalized();
    // The point on the axis nearest the bounding-box centre.
    const Vector3d on_axis = offset_n - offset_n.dot(h.axis) * h.axis;
    h.offset = centre + diameter * on_axis;
    h.order = order;
    const std::vector<double> angles = TestAngles(order, options.continuous_angles_deg);
    double mean = 0, outliers = 0, miss = 0;
    Score(h.axis, on_axis, angles, false, &mean, &outliers, &miss);
    const bool geometric = mean < options.accept_spacings * spacing_n && outliers < kMaxOutliers;
    if (geometric && target_colours.cols() > 0) {
      Score(h.axis, on_axis, angles, true, &mean, &outliers, &miss);
    }
    h.error = mean * diameter;
    h.outliers = outliers;
    h.colour_miss = miss;
    h.geometric = geometric;
    h.accepted = geometric && miss <= options.max_colour_miss;
    return h;
  }

  AxisHypothesis Refine(const Vector3d& axis0, const Vector3d& offset0_n, int order) const {
    const std::vector<double> angles = TestAngles(order, options.continuous_angles_deg);
    Vector3d a = axis0.normalized(), c = offset0_n;
    Eigen::Matrix<double, 6, 1> m = Eigen::Matrix<double, 6, 1>::Zero(), v = m;
    const double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
    double best_loss = INFINITY;
    Vector3d best_a = a, best_c = c;
    const Eigen::Index num_queries = std::min<Eigen::Index>(options.refine_queries, queries.cols());
    const double n = static_cast<double>(angles.size() * num_queries);
    for (int it = 0; it < options.iterations; ++it) {
      const Vector3d ah = a.normalized();
      double loss = 0;
      Vector3d g_ah = Vector3d::Zero(), g_c = Vector3d::Zero();
      for (const double angle : angles) {
        const Matrix3d R = Eigen::AngleAxisd(angle, ah).toRotationMatrix();
        const double s = std::sin(angle), one_minus_cos = 1 - std::cos(angle);
        const Matrix3d I_minus_R_t = (Matrix3d::Identity() - R).transpose();
        for (Eigen::Index i = 0; i < num_queries; ++i) {
          const Vector3d q = queries.col(i) - c;
          const Vector3d y = R * q + c;
          const Vector3d r = y - Nearest(y);
          const double d = r.norm();
          loss += d;
          if (d < 1e-12) continue;
          const Vector3d u = r / d;
          g_c += I_minus_R_t * u;
          const Matrix3d J = -s * Skew(q) + one_minus_cos * (ah.dot(q) * Matrix3d::Identity() +
                                                             ah * q.transpose());
          g_ah += J.transpose() * u;
        }
      }
      loss /= n;
      if (loss < best_loss) {
        best_loss = loss;
        best_a = ah;
        best_c = c;
      }
      // Gradient with respect to the unnormalised axis: project onto the tangent plane.
      const Vector3d g_a = (Matrix3d::Identity() - ah * ah.transpose()) * g_ah / (n * a.norm());
      Eigen::Matrix<double, 6, 1> g;
      g << g_a, (options.optimise_centre ? Vector3d(g_c / n) : Vector3d::Zero());
      m = beta1 * m + (1 - beta1) * g;
      v = beta2 * v + (1 - beta2) * g.cwiseProduct(g);
      const double lr =
          options.learning_rate * std::pow(0.05, static_cast<double>(it) / options.iterations);
      const Eigen::Matrix<double, 6, 1> m_hat = m / (1 - std::pow(beta1, it + 1));
      const Eigen::Matrix<double, 6, 1> v_hat = v / (1 - std::pow(beta2, it + 1));
      const Eigen::Matrix<double, 6, 1> step =
          lr * m_hat.cwiseQuotient((v_hat.cwiseSqrt().array() + eps).matrix());
      a = (a - step.head<3>()).normalized();
      c -= step.tail<3>();
    }
    return Make(best_a, best_c, order);
  }
};

SymmetryDiscovery::SymmetryDiscovery(const Mesh& mesh, const SymmetryDiscoveryOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  mesh.Check("SymmetryDiscovery");
  Impl& s = *impl_;
  s.options = options;
  s.centre = ComputeBoundingBox(mesh).centre();
  s.diameter = Diameter(mesh);
  SYMFM6D_CHECK(s.diameter > 0, "SymmetryDiscovery: the mesh has zero extent");
  const SurfaceSamples targets = SampleSurface(mesh, options.num_targets, options.seed);
  const SurfaceSamples queries = SampleSurface(mesh, options.num_queries, options.seed + 1);
  s.targets = (targets.points.colwise() - s.centre) / s.diameter;
  s.queries = (queries.points.colwise() - s.centre) / s.diameter;
  s.spacing_n = 0.5 * std::sqrt(SurfaceArea(mesh) / options.num_targets) / s.diameter;
  if (options.use_texture && mesh.has_texture()) {
    auto colours = [&](const SurfaceSamples& samples) {
      Eigen::Matrix3Xd out(3, samples.points.cols());
      for (Eigen::Index i = 0; i < out.cols(); ++i) {
        out.col(i) = SampleTexture(mesh.texture, samples.uvs(0, i), samples.uvs(1, i));
      }
      return out;
    };
    s.target_colours = colours(targets);
    s.query_colours = colours(queries);
  }
  s.adaptor.points = &s.targets;
  s.tree = std::make_unique<KdTree>(3, s.adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

SymmetryDiscovery::~SymmetryDiscovery() = default;

double SymmetryDiscovery::spacing() const { return impl_->spacing_n * impl_->diameter; }

AxisHypothesis SymmetryDiscovery::Evaluate(const Vector3d& axis,
                                           const Vector3d& offset,
                                           int order) const {
  SYMFM6D_CHECK(axis.allFinite() && axis.norm() > 1e-12, "SymmetryDiscovery: bad axis");
  SYMFM6D_CHECK(order == 0 || order >= 2, "SymmetryDiscovery: order must be 0 or >= 2");
  return impl_->Make(axis, (offset - impl_->centre) / impl_->diameter, order);
}

AxisHypothesis SymmetryDiscovery::Refine(const Vector3d& axis,
                                         const Vector3d& offset,
                                         int order) const {
  SYMFM6D_CHECK(axis.allFinite() && axis.norm() > 1e-12, "SymmetryDiscovery: bad axis");
  SYMFM6D_CHECK(order == 0 || order >= 2, "SymmetryDiscovery: order must be 0 or >= 2");
  return impl_->Refine(axis, (offset - impl_->centre) / impl_->diameter, order);
}

AxisHypothesis SymmetryDiscovery::ClassifyAxis(const Vector3d& axis,
                                               const Vector3d& offset,
                                               bool refine) const {
  std::vector<int> orders = {0};
  for (int n = impl_->options.max_order; n >= 2; --n) orders.push_back(n);
  AxisHypothesis best;
  double best_ratio = INFINITY;
  for (const int order : orders) {
    const AxisHypothesis h = refine ? Refine(axis, offset, order) : Evaluate(axis, offset, order);
    if (h.accepted) return h;
    const double ratio = h.error / spacing();
    if (ratio < best_ratio) {
      best_ratio = ratio;
      best = h;
    }
  }
  return best;
}

namespace {

bool SameTransform(const Rigid3d& a, const Rigid3d& b, double tolerance_m) {
  return geometry::RotationAngleDegrees(a.rotation(), b.rotation()) * M_PI / 180 < kSameAxisRad &&
         (a.translation() - b.translation()).norm() < tolerance_m;
}

// Whether t is (approximately) continuous ∘ discrete of `symmetry`, or the identity.
bool InGroup(const geometry::ObjectSymmetry& symmetry, const Rigid3d& t, double tolerance_m) {
  std::vector<Rigid3d> discrete = {Rigid3d()};
  discrete.insert(discrete.end(), symmetry.discrete.begin(), symmetry.discrete.end());
  for (const Rigid3d& d : discrete) {
    const Rigid3d rest = t * d.Inverse();
    if (SameTransform(rest, Rigid3d(), tolerance_m)) return true;
    const Eigen::AngleAxisd aa(rest.rotation());
    for (const geometry::ContinuousSymmetry& c : symmetry.continuous) {
      if (std::abs(aa.axis().dot(c.axis)) > std::cos(kSameAxisRad) &&
          (rest * c.offset - c.offset).norm() < tolerance_m) {
        return true;
      }
    }
  }
  return false;
}

}  // namespace

geometry::ObjectSymmetry SymmetryDiscovery::Discover() const {
  const Impl& s = *impl_;
  // Candidate axes: principal axes, box axes and pairwise bisectors of each set.
  std::vector<Vector3d> sets[2];
  const Vector3d mean = s.targets.rowwise().mean();
  const Eigen::Matrix3Xd centred = s.targets.colwise() - mean;
  const Eigen::SelfAdjointEigenSolver<Matrix3d> pca(centred * centred.transpose());
  for (int k = 0; k < 3; ++k) {
    sets[0].push_back(pca.eigenvectors().col(k).normalized());
    sets[1].push_back(Vector3d::Unit(k));
  }
  std::vector<Vector3d> candidates;
  auto add = [&](const Vector3d& axis) {
    for (const Vector3d& c : candidates) {
      if (std::abs(c.dot(axis)) > std::cos(kSameAxisRad)) return;
    }
    candidates.push_back(axis);
  };
  for (const auto& set : sets) {
    for (const Vector3d& a : set) add(a);
    for (int i = 0; i < 3; ++i) {
      for (int j = i + 1; j < 3; ++j) {
        add((set[i] + set[j]).normalized());
        add((set[i] - set[j]).normalized());
      }
    }
  }
  std::vector<int> orders = {0};
  for (int n = s.options.max_order; n >= 2; --n) orders.push_back(n);
  std::vector<AxisHypothesis> found;
  for (const Vector3d& axis : candidates) {
    for (const int order : orders) {
      AxisHypothesis h = Evaluate(axis, s.centre, order);
      // Geometrically symmetric but the texture differs: refining cannot help.
      if (h.geometric && !h.accepted) continue;
      if (h.error < 3 * s.options.accept_spacings * spacing() && h.outliers < 0.05) {
        // Promising (or accepted, but from an inexact candidate such as a principal axis):
        // refine, and keep the better of the two.
        const AxisHypothesis refined = Refine(axis, s.centre, order);
        if (refined.accepted && (!h.accepted || refined.error < h.error)) h = refined;
      }
      if (h.accepted) {
        found.push_back(h);
        break;
      }
    }
  }
  // Continuous axes first, then discrete ones by decreasing order.
  std::stable_sort(
      found.begin(), found.end(), [](const AxisHypothesis& a, const AxisHypothesis& b) {
        const int ka = a.order == 0 ? 1000 : a.order, kb = b.order == 0 ? 1000 : b.order;
        return ka > kb;
      });
  const double tolerance = 0.01 * s.diameter;
  geometry::ObjectSymmetry symmetry;
  for (const AxisHypothesis& h : found) {
    if (h.order == 0) {
      bool known = false;
      for (const auto& c : symmetry.continuous) {
        known = known || std::abs(c.axis.dot(h.axis)) > std::cos(kSameAxisRad);
      }
      if (!known) symmetry.continuous.push_back({h.axis, h.offset});
      continue;
    }
    for (int k = 1; k < h.order; ++k) {
      const Rigid3d r = Rigid3d::AxisAngle(h.axis, 2 * M_PI * k / h.order, h.offset);
      if (!InGroup(symmetry, r, tolerance)) symmetry.discrete.push_back(r);
    }
  }
  if (symmetry.continuous.empty() && !symmetry.discrete.empty()) {
    // Close the discrete group under composition.
    constexpr size_t kMaxGroup = 120;  // Larger than any finite rotation group of order <= 8 axes.
    std::vector<Rigid3d> group = {Rigid3d()};
    group.insert(group.end(), symmetry.discrete.begin(), symmetry.discrete.end());
    for (bool grown = true; grown && group.size() <= kMaxGroup;) {
      grown = false;
      const size_t size = group.size();
      for (size_t i = 0; i < size; ++i) {
        for (size_t j = 0; j < size; ++j) {
          const Rigid3d product = group[i] * group[j];
          bool known = false;
          for (const Rigid3d& g : group) known = known || SameTransform(g, product, tolerance);
          if (!known) {
            group.push_back(product);
            grown = true;
          }
        }
      }
    }
    // Inexact axes whose products do not close: keep the rotations found directly.
    if (group.size() <= kMaxGroup) symmetry.discrete.assign(group.begin() + 1, group.end());
  }
  return symmetry;
}

geometry::ObjectSymmetry DiscoverSymmetries(const Mesh& mesh,
                                            const SymmetryDiscoveryOptions& options) {
  return SymmetryDiscovery(mesh, options).Discover();
}

}  // namespace symfm6d::mesh
