#include "symfm6d/mesh/scanned_objects.h"

#include "symfm6d/core/check.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <unordered_map>

namespace symfm6d::mesh {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// FNV-1a: a name hash that is the same on every platform.
uint64_t HashName(const std::string& name) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : name) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

// Drops faces with a repeated corner, zero area, or the same corners as an earlier face, then
// unreferenced vertices. Keeps UVs, normals and texture of what remains.
Mesh DropBadFaces(const Mesh& mesh) {
  std::set<std::array<int, 3>> seen;
  std::vector<int> keep;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int a = mesh.faces(0, f), b = mesh.faces(1, f), c = mesh.faces(2, f);
    if (a == b || b == c || a == c) continue;
    const Vector3d pa = mesh.vertices.col(a), pb = mesh.vertices.col(b), pc = mesh.vertices.col(c);
    if ((pb - pa).cross(pc - pa).squaredNorm() <= 0) continue;
    std::array<int, 3> key = {a, b, c};
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) continue;
    keep.push_back(f);
  }
  Mesh out = mesh;
  out.faces.resize(3, static_cast<Eigen::Index>(keep.size()));
  for (size_t i = 0; i < keep.size(); ++i) out.faces.col(i) = mesh.faces.col(keep[i]);
  return CompactVertices(out);
}

// Box projection charts: +x, −x, +y, −y, +z, −z; chart f covers cell (f % 3, f / 3) of a 3×2
// atlas, inset by kInset so that bilinear lookups stay inside their chart.
constexpr double kInset = 0.02;
constexpr int kChartU[6] = {1, 2, 2, 0, 0, 1};  // In-chart u coordinate: this object axis.
constexpr int kChartV[6] = {2, 1, 0, 2, 1, 0};  // In-chart v coordinate.

int ChartOf(const Vector3d& normal) {
  int axis = 0;
  normal.cwiseAbs().maxCoeff(&axis);
  return 2 * axis + (normal(axis) < 0 ? 1 : 0);
}

Vector2d ChartUv(int chart, const Vector3d& p, const BoundingBox& box) {
  const Vector3d size = box.size().cwiseMax(1e-12);
  const double a = (p(kChartU[chart]) - box.min(kChartU[chart])) / size(kChartU[chart]);
  const double b = (p(kChartV[chart]) - box.min(kChartV[chart])) / size(kChartV[chart]);
  const int cx = chart % 3, cy = chart / 3;
  return Vector2d((cx + kInset + a * (1 - 2 * kInset)) / 3.0,
                  (cy + kInset + b * (1 - 2 * kInset)) / 2.0);
}

// A procedural pattern: smooth colour fields at two scales, painted spots and strokes, and fine
// grain, so the surface has SIFT features and no two scans look alike. BGR, side × side.
cv::Mat PatternTexture(int side, uint64_t seed) {
  cv::RNG rng(seed);
  const cv::Vec3d base(rng.uniform(60.0, 200.0), rng.uniform(60.0, 200.0),
                       rng.uniform(60.0, 200.0));
  cv::Mat field(side, side, CV_32FC3, cv::Scalar(base[0], base[1], base[2]));
  for (const int cells : {6, 24}) {
    cv::Mat coarse(cells, cells, CV_32FC3);
    rng.fill(coarse, cv::RNG::UNIFORM, cv::Scalar::all(cells == 6 ? -70 : -30),
             cv::Scalar::all(cells == 6 ? 70 : 30));
    cv::Mat smooth;
    cv::resize(coarse, smooth, field.size(), 0, 0, cv::INTER_CUBIC);
    field += smooth;
  }
  cv::Mat texture;
  field.convertTo(texture, CV_8UC3);
  const int spots = std::max(20, side * side / 2500);
  for (int i = 0; i < spots; ++i) {
    const cv::Point centre(rng.uniform(0, side), rng.uniform(0, side));
    const cv::Scalar colour(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
    const int radius = rng.uniform(std::max(2, side / 200), std::max(3, side / 40));
    if (i % 3 == 0) {
      const cv::Point end = centre + cv::Point(rng.uniform(-side / 12, side / 12 + 1),
                                               rng.uniform(-side / 12, side / 12 + 1));
      cv::line(texture, centre, end, colour, std::max(1, radius / 2), cv::LINE_AA);
    } else {
      cv::ellipse(texture, centre, cv::Size(radius, std::max(1, radius * rng.uniform(1, 3) / 2)),
                  rng.uniform(0.0, 180.0), 0, 360, colour, cv::FILLED, cv::LINE_AA);
    }
  }
  cv::Mat grain(side, side, CV_8UC3);
  rng.fill(grain, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(6));
  cv::Mat out;
  cv::add(texture, grain, out, cv::noArray(), CV_8UC3);
  return out;
}

// Box-projected UVs and the pattern texture. Normals of the unsplit surface are kept.
Mesh AddBoxProjectedTexture(const Mesh& mesh, int texture_size, uint64_t seed) {
  const Eigen::Matrix3Xd face_normals = FaceNormals(mesh);
  const BoundingBox box = ComputeBoundingBox(mesh);
  std::unordered_map<int64_t, int> index_of;  // vertex * 6 + chart -> new vertex.
  std::vector<int> source;
  std::vector<Vector2d> uvs;
  Mesh out;
  out.faces.resize(3, mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int chart = ChartOf(face_normals.col(f));
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.faces(k, f);
      const auto [it, inserted] =
          index_of.emplace(static_cast<int64_t>(v) * 6 + chart, static_cast<int>(source.size()));
      if (inserted) {
        source.push_back(v);
        uvs.push_back(ChartUv(chart, mesh.vertices.col(v), box));
      }
      out.faces(k, f) = it->second;
    }
  }
  const Eigen::Index n = static_cast<Eigen::Index>(source.size());
  out.vertices.resize(3, n);
  out.normals.resize(3, n);
  out.uvs.resize(2, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    out.vertices.col(i) = mesh.vertices.col(source[i]);
    out.normals.col(i) = mesh.normals.col(source[i]);
    out.uvs.col(i) = uvs[i];
  }
  out.texture = PatternTexture(texture_size, seed);
  return out;
}

}  // namespace

void ScanOptions::Check() const {
  SYMFM6D_CHECK(std::isfinite(size_m) && size_m > 0 && size_m <= 2,
                "ScanOptions.size_m must be in (0, 2] metres, got ", size_m);
  SYMFM6D_CHECK(max_faces == 0 || max_faces >= 100,
                "ScanOptions.max_faces must be 0 (keep all) or >= 100, got ", max_faces);
  SYMFM6D_CHECK(texture_size >= 64 && texture_size <= 8192,
                "ScanOptions.texture_size must be in [64, 8192], got ", texture_size);
}

Mesh ClusterVertices(const Mesh& mesh, double cell_m) {
  SYMFM6D_CHECK(std::isfinite(cell_m) && cell_m > 0, "ClusterVertices: cell must be positive, got ",
                cell_m);
  const BoundingBox box = ComputeBoundingBox(mesh);
  std::map<std::array<int64_t, 3>, int> cluster_of_cell;
  std::vector<int> cluster(mesh.num_vertices());
  std::vector<Vector3d> sum;
  std::vector<int> count;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const Vector3d cell = ((mesh.vertices.col(v) - box.min) / cell_m).array().floor();
    const std::array<int64_t, 3> key = {static_cast<int64_t>(cell.x()),
                                        static_cast<int64_t>(cell.y()),
                                        static_cast<int64_t>(cell.z())};
    const auto [it, inserted] = cluster_of_cell.emplace(key, static_cast<int>(sum.size()));
    if (inserted) {
      sum.push_back(Vector3d::Zero());
      count.push_back(0);
    }
    cluster[v] = it->second;
    sum[it->second] += mesh.vertices.col(v);
    ++count[it->second];
  }
  Mesh out;
  out.vertices.resize(3, static_cast<Eigen::Index>(sum.size()));
  for (size_t c = 0; c < sum.size(); ++c) out.vertices.col(c) = sum[c] / count[c];
  out.faces.resize(3, mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) out.faces(k, f) = cluster[mesh.faces(k, f)];
  }
  return DropBadFaces(out);
}

Mesh DecimateToFaces(const Mesh& mesh, int max_faces) {
  SYMFM6D_CHECK(max_faces >= 100, "DecimateToFaces: max_faces must be >= 100, got ", max_faces);
  if (mesh.num_faces() <= max_faces) return mesh;
  // A clustered surface keeps about 2 faces per occupied cell, area / cell² cells: start a little
  // below that estimate and grow the cell until the mesh fits.
  double cell = 0.8 * std::sqrt(2 * SurfaceArea(mesh) / max_faces);
  for (int attempt = 0; attempt < 200; ++attempt, cell *= 1.1) {
    Mesh out = ClusterVertices(mesh, cell);
    if (out.num_faces() <= max_faces) return out;
  }
  SYMFM6D_THROW("DecimateToFaces: cannot reduce ", mesh.num_faces(), " faces to ", max_faces);
}

Mesh PrepareScan(const Mesh& raw, const std::string& name, const ScanOptions& options) {
  options.Check();
  raw.Check(name);
  Mesh mesh = DropBadFaces(raw);
  SYMFM6D_CHECK(mesh.num_faces() > 0, name, ": the scan has no face of positive area");
  const BoundingBox box = ComputeBoundingBox(mesh);
  const double longest = box.size().maxCoeff();
  SYMFM6D_CHECK(longest > 0, name, ": the scan has zero extent");
  const double scale = options.size_m / longest;
  mesh.vertices = ((mesh.vertices.colwise() - box.centre()) * scale).eval();
  const bool textured = mesh.has_texture();
  if (options.max_faces > 0 && mesh.num_faces() > options.max_faces) {
    SYMFM6D_CHECK(!textured, name, ": a textured mesh with ", mesh.num_faces(),
                  " faces is above max_faces ", options.max_faces,
                  " (decimation would lose its texture; raise max_faces or use 0)");
    mesh = DecimateToFaces(mesh, options.max_faces);  // Without normals.
  }
  // A uniform scale keeps unit normals; decimated or normal-less meshes get new ones.
  if (!mesh.has_normals()) ComputeVertexNormals(mesh);
  if (textured || !options.add_texture) return mesh;
  return AddBoxProjectedTexture(mesh, options.texture_size, options.seed ^ HashName(name));
}

std::vector<ModelEntry> LoadScannedObjects(const std::string& folder,
                                           int first_id,
                                           const ScanOptions& options) {
  SYMFM6D_CHECK(first_id >= 1, "LoadScannedObjects: first_id must be >= 1, got ", first_id);
  options.Check();
  SYMFM6D_CHECK(std::filesystem::is_directory(folder), folder,
                ": scan folder does not exist (bash scripts/fetch_scans.sh writes data/scans)");
  std::vector<ModelEntry> entries = ReadModelFolder(folder, 1.0);
  for (size_t i = 0; i < entries.size(); ++i) {
    ModelEntry& entry = entries[i];
    entry.id = first_id + static_cast<int>(i);
    try {
      entry.mesh = PrepareScan(entry.mesh, entry.name, options);
    } catch (const core::Error& error) {
      SYMFM6D_THROW(folder, "/", entry.name, ".*: ", error.what());
    }
    entry.symmetry = {};
  }
  return entries;
}

}  // namespace symfm6d::mesh
