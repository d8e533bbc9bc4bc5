#include "symfm6d/geometry/synthetic.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace symfm6d::geometry {

Eigen::Matrix3Xd SampleBoxSurface(const Eigen::Vector3d& size, int n, uint64_t seed) {
  SYMFM6D_CHECK(n >= 0 && (size.array() > 0).all(), "SampleBoxSurface: bad size or count");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double a = size.y() * size.z(), b = size.x() * size.z(), c = size.x() * size.y();
  Eigen::Matrix3Xd points(3, n);
  for (int i = 0; i < n; ++i) {
    const double face = unit(rng) * (a + b + c);
    const double s = unit(rng) - 0.5, t = unit(rng) - 0.5, sign = unit(rng) < 0.5 ? -0.5 : 0.5;
    Eigen::Vector3d p;
    if (face < a) {
      p << sign, s, t;
    } else if (face < a + b) {
      p << s, sign, t;
    } else {
      p << s, t, sign;
    }
    points.col(i) = p.cwiseProduct(size);
  }
  return points;
}

Eigen::Matrix3Xd SampleCylinderSurface(double radius, double height, int n, uint64_t seed) {
  SYMFM6D_CHECK(n >= 0 && radius > 0 && height > 0, "SampleCylinderSurface: bad size or count");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double side = 2 * M_PI * radius * height, cap = M_PI * radius * radius;
  Eigen::Matrix3Xd points(3, n);
  for (int i = 0; i < n; ++i) {
    const double phi = 2 * M_PI * unit(rng);
    if (unit(rng) * (side + 2 * cap) < side) {
      points.col(i) << radius * std::cos(phi), radius * std::sin(phi), height * (unit(rng) - 0.5);
    } else {
      const double r = radius * std::sqrt(unit(rng));
      points.col(i) << r * std::cos(phi), r * std::sin(phi),
          unit(rng) < 0.5 ? -0.5 * height : 0.5 * height;
    }
  }
  return points;
}

void VoteSimulation::Check() const {
  SYMFM6D_CHECK(noise_sigma >= 0, "VoteSimulation.noise_sigma must be >= 0");
  SYMFM6D_CHECK(outlier_fraction >= 0 && outlier_fraction <= 1,
                "VoteSimulation.outlier_fraction must be in [0, 1]");
  SYMFM6D_CHECK(outlier_extent >= 0, "VoteSimulation.outlier_extent must be >= 0");
}

ObjectVotes SimulateVotes(const Eigen::Matrix3Xd& surface_in_obj,
                          const Rigid3d& cam_from_obj,
                          const Eigen::Matrix3Xd& keypoints_in_obj,
                          const Eigen::Vector3d& centre_in_obj,
                          int n,
                          const VoteSimulation& simulation,
                          uint64_t seed) {
  simulation.Check();
  SYMFM6D_CHECK(surface_in_obj.cols() > 0 && n > 0, "SimulateVotes: no surface points");
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> gauss(0.f, static_cast<float>(simulation.noise_sigma));
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  const float extent = static_cast<float>(simulation.outlier_extent);
  std::uniform_real_distribution<float> far(-extent, extent);
  std::uniform_int_distribution<Eigen::Index> pick(0, surface_in_obj.cols() - 1);
  const Eigen::Index k = keypoints_in_obj.cols();
  ObjectVotes votes;
  votes.points.resize(3, n);
  votes.centre_offsets.resize(3, n);
  votes.keypoint_offsets.assign(k, Eigen::Matrix3Xf(3, n));
  const Eigen::Vector3f centre = (cam_from_obj * centre_in_obj).cast<float>();
  std::vector<Eigen::Vector3f> kps(k);
  for (Eigen::Index j = 0; j < k; ++j)
    kps[j] = (cam_from_obj * Eigen::Vector3d(keypoints_in_obj.col(j))).cast<float>();
  auto noisy = [&](const Eigen::Vector3f& target) -> Eigen::Vector3f {
    if (unit(rng) < simulation.outlier_fraction)
      return target + Eigen::Vector3f(far(rng), far(rng), far(rng));
    return target + Eigen::Vector3f(gauss(rng), gauss(rng), gauss(rng));
  };
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f p =
        (cam_from_obj * Eigen::Vector3d(surface_in_obj.col(pick(rng)))).cast<float>();
    votes.points.col(i) = p;
    votes.centre_offsets.col(i) = p - noisy(centre);
    for (Eigen::Index j = 0; j < k; ++j) votes.keypoint_offsets[j].col(i) = p - noisy(kps[j]);
  }
  return votes;
}

Eigen::Matrix3Xd FarthestPointSample(const Eigen::Matrix3Xd& points, int k) {
  SYMFM6D_CHECK(k >= 1 && k <= points.cols(), "FarthestPointSample: cannot pick ", k, " of ",
                points.cols(), " points");
  const Eigen::Vector3d centroid = points.rowwise().mean();
  Eigen::Index first = 0;
  (points.colwise() - centroid).colwise().squaredNorm().maxCoeff(&first);
  Eigen::Matrix3Xd out(3, k);
  // Squared distance of every point to the nearest picked one.
  std::vector<double> nearest(points.cols());
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    nearest[j] = (points.col(j) - points.col(first)).squaredNorm();
  }
  out.col(0) = points.col(first);
  for (int i = 1; i < k; ++i) {
    const Eigen::Index next = std::max_element(nearest.begin(), nearest.end()) - nearest.begin();
    out.col(i) = points.col(next);
    for (Eigen::Index j = 0; j < points.cols(); ++j) {
      nearest[j] = std::min(nearest[j], (points.col(j) - points.col(next)).squaredNorm());
    }
  }
  return out;
}

}  // namespace symfm6d::geometry
