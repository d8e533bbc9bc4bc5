#include "symfm6d/mesh/mesh.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/geometry/synthetic.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>

namespace symfm6d::mesh {

void Mesh::Check(const std::string& what) const {
  SYMFM6D_CHECK(num_vertices() > 0, what, ": mesh is empty (no vertices)");
  SYMFM6D_CHECK(num_faces() > 0, what, ": mesh has no faces (", num_vertices(), " vertices)");
  SYMFM6D_CHECK_FINITE(vertices, what, ": vertices");
  SYMFM6D_CHECK(faces.minCoeff() >= 0 && faces.maxCoeff() < num_vertices(), what,
                ": face index out of range [0, ", num_vertices(), ")");
  if (has_normals()) {
    SYMFM6D_CHECK(normals.cols() == vertices.cols(), what, ": ", normals.cols(), " normals for ",
                  num_vertices(), " vertices");
    SYMFM6D_CHECK_FINITE(normals, what, ": normals");
  }
  if (has_uvs()) {
    SYMFM6D_CHECK(uvs.cols() == vertices.cols(), what, ": ", uvs.cols(), " UVs for ",
                  num_vertices(), " vertices");
    SYMFM6D_CHECK_FINITE(uvs, what, ": UVs");
  }
  if (has_texture()) {
    SYMFM6D_CHECK(has_uvs(), what, ": has a texture but no UVs");
    SYMFM6D_CHECK(texture.type() == CV_8UC3, what, ": texture must be CV_8UC3 (BGR), got type ",
                  texture.type());
  }
}

Eigen::Matrix<double, 3, 8> BoundingBox::Corners() const {
  Eigen::Matrix<double, 3, 8> corners;
  for (int i = 0; i < 8; ++i) {
    corners(0, i) = (i & 4) ? max.x() : min.x();
    corners(1, i) = (i & 2) ? max.y() : min.y();
    corners(2, i) = (i & 1) ? max.z() : min.z();
  }
  return corners;
}

BoundingBox ComputeBoundingBox(const Eigen::Matrix3Xd& points) {
  SYMFM6D_CHECK(points.cols() > 0, "ComputeBoundingBox: no points");
  BoundingBox box;
  box.min = points.rowwise().minCoeff();
  box.max = points.rowwise().maxCoeff();
  return box;
}

BoundingBox ComputeBoundingBox(const Mesh& mesh) { return ComputeBoundingBox(mesh.vertices); }

namespace {

// Index of the column of `points` farthest from `p`, and the distance.
std::pair<Eigen::Index, double> Farthest(const Eigen::Matrix3Xd& points, const Eigen::Vector3d& p) {
  Eigen::Index index = 0;
  const double d2 = (points.colwise() - p).colwise().squaredNorm().maxCoeff(&index);
  return {index, std::sqrt(d2)};
}

double ExactDiameter(const Eigen::Matrix3Xd& points) {
  double best = 0;
  for (Eigen::Index i = 0; i + 1 < points.cols(); ++i) {
    const auto rest = points.rightCols(points.cols() - i - 1);
    best = std::max(best, (rest.colwise() - points.col(i)).colwise().squaredNorm().maxCoeff());
  }
  return std::sqrt(best);
}

}  // namespace

double Diameter(const Eigen::Matrix3Xd& points, int exact_limit) {
  SYMFM6D_CHECK(points.cols() > 0, "Diameter: no points");
  SYMFM6D_CHECK_FINITE(points, "Diameter: points");
  if (points.cols() <= exact_limit) return ExactDiameter(points);
  // Candidates: extreme points along Fibonacci-sphere directions (both signs) plus an FPS sample.
  const int num_directions = 512;
  std::vector<Eigen::Index> candidates;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < num_directions; ++i) {
    const double z = 1.0 - (i + 0.5) / num_directions;  // Half sphere: ± covers the rest.
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Eigen::Vector3d dir(r * std::cos(golden * i), r * std::sin(golden * i), z);
    const Eigen::VectorXd proj = points.transpose() * dir;
    Eigen::Index lo = 0, hi = 0;
    proj.minCoeff(&lo);
    proj.maxCoeff(&hi);
    candidates.push_back(lo);
    candidates.push_back(hi);
  }
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  Eigen::Matrix3Xd cand(3, candidates.size() + 256);
  for (size_t i = 0; i < candidates.size(); ++i) cand.col(i) = points.col(candidates[i]);
  cand.rightCols(256) = geometry::FarthestPointSample(points, 256);
  Eigen::Index best_a = 0, best_b = 0;
  double best = -1;
  for (Eigen::Index i = 0; i < cand.cols(); ++i) {
    Eigen::Index j = 0;
    const double d = (cand.colwise() - cand.col(i)).colwise().squaredNorm().maxCoeff(&j);
    if (d > best) {
      best = d;
      best_a = i;
      best_b = j;
    }
  }
  // Refine: alternate farthest-point queries over all points from the current endpoints.
  Eigen::Vector3d a = cand.col(best_a), b = cand.col(best_b);
  double diameter = std::sqrt(best);
  for (int iteration = 0; iteration < 10; ++iteration) {
    const auto [ia, da] = Farthest(points, b);
    const auto [ib, db] = Farthest(points, points.col(ia));
    const double d = std::max(da, db);
    if (d <= diameter * (1 + 1e-15)) break;
    diameter = d;
    a = points.col(ia);
    b = points.col(ib);
  }
  return diameter;
}

double Diameter(const Mesh& mesh, int exact_limit) { return Diameter(mesh.vertices, exact_limit); }

Eigen::VectorXd FaceAreas(const Mesh& mesh) {
  Eigen::VectorXd areas(mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f));
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f));
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f));
    areas(f) = 0.5 * (b - a).cross(c - a).norm();
  }
  return areas;
}

double SurfaceArea(const Mesh& mesh) { return FaceAreas(mesh).sum(); }

Eigen::Matrix3Xd FaceNormals(const Mesh& mesh) {
  Eigen::Matrix3Xd normals(3, mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f));
    const Eigen::Vector3d n =
        (mesh.vertices.col(mesh.faces(1, f)) - a).cross(mesh.vertices.col(mesh.faces(2, f)) - a);
    const double norm = n.norm();
    normals.col(f) = norm > 0 ? Eigen::Vector3d(n / norm) : Eigen::Vector3d::Zero();
  }
  return normals;
}

void ComputeVertexNormals(Mesh& mesh) {
  Eigen::Matrix3Xd sum = Eigen::Matrix3Xd::Zero(3, mesh.num_vertices());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f));
    // The unnormalised cross product is twice the area times the unit normal.
    const Eigen::Vector3d n =
        (mesh.vertices.col(mesh.faces(1, f)) - a).cross(mesh.vertices.col(mesh.faces(2, f)) - a);
    for (int k = 0; k < 3; ++k) sum.col(mesh.faces(k, f)) += n;
  }
  mesh.normals.resize(3, mesh.num_vertices());
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    const double norm = sum.col(i).norm();
    mesh.normals.col(i) =
        norm > 1e-300 ? Eigen::Vector3d(sum.col(i) / norm) : Eigen::Vector3d::UnitZ();
  }
}

SurfaceSamples SampleSurface(const Mesh& mesh, int n, uint64_t seed) {
  mesh.Check("SampleSurface");
  SYMFM6D_CHECK(n >= 1, "SampleSurface: n must be >= 1, got ", n);
  const Eigen::VectorXd areas = FaceAreas(mesh);
  std::vector<double> cumulative(areas.size());
  double total = 0;
  for (Eigen::Index f = 0; f < areas.size(); ++f) cumulative[f] = (total += areas(f));
  SYMFM6D_CHECK(total > 0, "SampleSurface: mesh has zero surface area");
  const Eigen::Matrix3Xd face_normals = FaceNormals(mesh);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  SurfaceSamples out;
  out.points.resize(3, n);
  out.normals.resize(3, n);
  out.face_ids.resize(n);
  if (mesh.has_uvs()) out.uvs.resize(2, n);
  for (int i = 0; i < n; ++i) {
    const double target = uniform(rng) * total;
    int f = static_cast<int>(std::upper_bound(cumulative.begin(), cumulative.end(), target) -
                             cumulative.begin());
    f = std::min(f, mesh.num_faces() - 1);
    const double r1 = std::sqrt(uniform(rng)), r2 = uniform(rng);
    const double w0 = 1 - r1, w1 = r1 * (1 - r2), w2 = r1 * r2;
    const int a = mesh.faces(0, f), b = mesh.faces(1, f), c = mesh.faces(2, f);
    out.points.col(i) =
        w0 * mesh.vertices.col(a) + w1 * mesh.vertices.col(b) + w2 * mesh.vertices.col(c);
    out.normals.col(i) = face_normals.col(f);
    out.face_ids(i) = f;
    if (mesh.has_uvs()) {
      out.uvs.col(i) = w0 * mesh.uvs.col(a) + w1 * mesh.uvs.col(b) + w2 * mesh.uvs.col(c);
    }
  }
  return out;
}

Eigen::Vector3d SampleTexture(const cv::Mat& texture, double u, double v) {
  SYMFM6D_CHECK(!texture.empty() && texture.type() == CV_8UC3,
                "SampleTexture: texture must be a non-empty CV_8UC3 image");
  u -= std::floor(u);
  v -= std::floor(v);
  const double x = u * texture.cols - 0.5, y = (1.0 - v) * texture.rows - 0.5;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  auto at = [&](int xx, int yy) {
    xx = std::clamp(xx, 0, texture.cols - 1);
    yy = std::clamp(yy, 0, texture.rows - 1);
    const cv::Vec3b& p = texture.at<cv::Vec3b>(yy, xx);
    return Eigen::Vector3d(p[0], p[1], p[2]);
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

Mesh CompactVertices(const Mesh& mesh) {
  std::vector<int> new_index(mesh.num_vertices(), -1);
  std::vector<int> order;
  Mesh out;
  out.faces.resize(3, mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& index = new_index[mesh.faces(k, f)];
      if (index < 0) {
        index = static_cast<int>(order.size());
        order.push_back(mesh.faces(k, f));
      }
      out.faces(k, f) = index;
    }
  }
  const int n = static_cast<int>(order.size());
  out.vertices.resize(3, n);
  if (mesh.has_normals()) out.normals.resize(3, n);
  if (mesh.has_uvs()) out.uvs.resize(2, n);
  for (int i = 0; i < n; ++i) {
    out.vertices.col(i) = mesh.vertices.col(order[i]);
    if (mesh.has_normals()) out.normals.col(i) = mesh.normals.col(order[i]);
    if (mesh.has_uvs()) out.uvs.col(i) = mesh.uvs.col(order[i]);
  }
  out.texture = mesh.texture;
  return out;
}

Mesh SubdivideLongEdges(const Mesh& mesh, double max_edge_m) {
  mesh.Check("SubdivideLongEdges");
  SYMFM6D_CHECK(max_edge_m > 0 && std::isfinite(max_edge_m),
                "SubdivideLongEdges: max_edge_m must be positive, got ", max_edge_m);
  std::map<std::array<double, 3>, int> index_of;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  auto vertex = [&](const Eigen::Vector3d& p) {
    const auto [it, inserted] = index_of.emplace(std::array<double, 3>{p.x(), p.y(), p.z()},
                                                 static_cast<int>(vertices.size()));
    if (inserted) vertices.push_back(p);
    return it->second;
  };
  // Triangles still to split, as corner positions.
  std::vector<std::array<Eigen::Vector3d, 3>> stack;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    stack.push_back({mesh.vertices.col(mesh.faces(0, f)), mesh.vertices.col(mesh.faces(1, f)),
                     mesh.vertices.col(mesh.faces(2, f))});
    while (!stack.empty()) {
      const std::array<Eigen::Vector3d, 3> t = stack.back();
      stack.pop_back();
      // Edge k runs from corner k to corner k + 1.
      int longest = 0;
      double longest_length = 0;
      for (int k = 0; k < 3; ++k) {
        const double length = (t[(k + 1) % 3] - t[k]).norm();
        if (length > longest_length) {
          longest_length = length;
          longest = k;
        }
      }
      if (longest_length <= max_edge_m) {
        faces.emplace_back(vertex(t[0]), vertex(t[1]), vertex(t[2]));
        continue;
      }
      const Eigen::Vector3d& a = t[longest];
      const Eigen::Vector3d& b = t[(longest + 1) % 3];
      const Eigen::Vector3d& c = t[(longest + 2) % 3];
      const Eigen::Vector3d mid = 0.5 * (a + b);
      stack.push_back({a, mid, c});  // Both halves keep the orientation of the face.
      stack.push_back({mid, b, c});
    }
  }
  Mesh out;
  out.vertices.resize(3, static_cast<Eigen::Index>(vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i)
    out.vertices.col(static_cast<Eigen::Index>(i)) = vertices[i];
  out.faces.resize(3, static_cast<Eigen::Index>(faces.size()));
  for (size_t f = 0; f < faces.size(); ++f) out.faces.col(static_cast<Eigen::Index>(f)) = faces[f];
  return out;
}

void TransformMesh(Mesh& mesh,
                   const Eigen::Matrix3d& rotation,
                   const Eigen::Vector3d& translation) {
  geometry::TransformColumnsInPlace(rotation, translation, mesh.vertices);
  // Column by column, for the reason TransformColumnsInPlace gives.
  for (Eigen::Index i = 0; i < mesh.normals.cols(); ++i)
    mesh.normals.col(i) = rotation * mesh.normals.col(i);
}

}  // namespace symfm6d::mesh
