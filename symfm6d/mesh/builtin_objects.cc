#include "symfm6d/mesh/builtin_objects.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/rigid3.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>

namespace symfm6d::mesh {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using geometry::Rigid3d;

using Colour = cv::Vec3b;  // BGR.
/// Maps a chart coordinate (u, v) in [0, 1]² to an object-frame surface point and normal.
using ChartFn = std::function<void(double u, double v, Vector3d* p, Vector3d* n)>;
/// The procedural appearance: colour of the surface at an object-frame point with normal n.
using ColourFn = std::function<Colour(const Vector3d& p, const Vector3d& n)>;
/// Draws on the baked chart image (labels, text), in chart pixels (row 0 = v 1).
using DecorateFn = std::function<void(cv::Mat& chart)>;

Colour Bgr(int r, int g, int b) {
  return Colour(static_cast<uchar>(b), static_cast<uchar>(g), static_cast<uchar>(r));
}

Colour Mix(const Colour& a, const Colour& b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  Colour out;
  for (int c = 0; c < 3; ++c) out[c] = static_cast<uchar>(std::lround((1 - t) * a[c] + t * b[c]));
  return out;
}

// A deterministic hash of integer coordinates to [0, 1).
double Hash01(int64_t a, int64_t b, int64_t c) {
  uint64_t h = static_cast<uint64_t>(a) * 0x9E3779B97F4A7C15ULL ^
               static_cast<uint64_t>(b) * 0xC2B2AE3D27D4EB4FULL ^
               static_cast<uint64_t>(c) * 0x165667B19E3779F9ULL;
  h ^= h >> 33;
  h *= 0xFF51AFD7ED558CCDULL;
  h ^= h >> 33;
  return static_cast<double>(h >> 11) / static_cast<double>(1ULL << 53);
}

// One mesh part with its own texture chart.
struct Part {
  Mesh mesh;  // UVs in the part's chart, [0, 1]².
  ChartFn chart;
  ColourFn colour;
  DecorateFn decorate;
};

void TransformPart(Part& part, const Rigid3d& new_from_old) {
  TransformMesh(part.mesh, new_from_old.rotation(), new_from_old.translation());
  ChartFn old = part.chart;
  part.chart = [old, new_from_old](double u, double v, Vector3d* p, Vector3d* n) {
    old(u, v, p, n);
    *p = new_from_old * *p;
    *n = new_from_old.rotation() * *n;
  };
}

void AddTriangle(std::vector<Eigen::Vector3i>& faces,
                 const std::vector<Vector3d>& vertices,
                 int a,
                 int b,
                 int c) {
  const double area = (vertices[b] - vertices[a]).cross(vertices[c] - vertices[a]).norm();
  if (area > 1e-14) faces.emplace_back(a, b, c);
}

Mesh ToMesh(const std::vector<Vector3d>& vertices,
            const std::vector<Vector2d>& uvs,
            const std::vector<Eigen::Vector3i>& faces) {
  Mesh mesh;
  mesh.vertices.resize(3, vertices.size());
  mesh.uvs.resize(2, uvs.size());
  mesh.faces.resize(3, faces.size());
  for (size_t i = 0; i < vertices.size(); ++i) mesh.vertices.col(i) = vertices[i];
  for (size_t i = 0; i < uvs.size(); ++i) mesh.uvs.col(i) = uvs[i];
  for (size_t i = 0; i < faces.size(); ++i) mesh.faces.col(i) = faces[i];
  return mesh;
}

// Surface of revolution about z. `polylines`: (r, z) profile pieces, traversed so that the
// outside is on the right (outward meridian normal (dz, −dr)); a corner between pieces is sharp.
// x is scaled by sx and y by sy (an elliptic section when they differ). Chart: u = angle / 2π,
// v = arc length along the profile.
Part Revolution(const std::vector<std::vector<Vector2d>>& polylines,
                int segments,
                double sx = 1,
                double sy = 1) {
  double total = 0;
  for (const auto& line : polylines) {
    for (size_t i = 0; i + 1 < line.size(); ++i) total += (line[i + 1] - line[i]).norm();
  }
  SYMFM6D_CHECK(total > 0, "Revolution: empty profile");
  std::vector<Vector3d> vertices;
  std::vector<Vector2d> uvs;
  std::vector<Eigen::Vector3i> faces;
  double length = 0;
  for (const auto& line : polylines) {
    const int base = static_cast<int>(vertices.size());
    for (size_t i = 0; i < line.size(); ++i) {
      if (i > 0) length += (line[i] - line[i - 1]).norm();
      for (int s = 0; s <= segments; ++s) {
        const double theta = 2 * M_PI * s / segments;
        vertices.emplace_back(sx * line[i].x() * std::cos(theta),
                              sy * line[i].x() * std::sin(theta), line[i].y());
        uvs.emplace_back(static_cast<double>(s) / segments, length / total);
      }
    }
    const int ring = segments + 1;
    for (size_t i = 0; i + 1 < line.size(); ++i) {
      for (int s = 0; s < segments; ++s) {
        const int a = base + static_cast<int>(i) * ring + s, b = a + 1, c = b + ring, d = a + ring;
        AddTriangle(faces, vertices, a, b, c);
        AddTriangle(faces, vertices, a, c, d);
      }
    }
  }
  Part part;
  part.mesh = ToMesh(vertices, uvs, faces);
  part.chart = [polylines, total, sx, sy](double u, double v, Vector3d* p, Vector3d* n) {
    double target = std::clamp(v, 0.0, 1.0) * total;
    Vector2d point = polylines.back().back(), tangent(1, 0);
    bool found = false;
    for (const auto& line : polylines) {
      for (size_t i = 0; i + 1 < line.size() && !found; ++i) {
        const double len = (line[i + 1] - line[i]).norm();
        if (len <= 0) continue;
        if (target <= len) {
          point = line[i] + (target / len) * (line[i + 1] - line[i]);
          tangent = (line[i + 1] - line[i]) / len;
          found = true;
        }
        target -= len;
      }
      if (found) break;
    }
    const double theta = 2 * M_PI * u;
    *p = Vector3d(sx * point.x() * std::cos(theta), sy * point.x() * std::sin(theta), point.y());
    *n = Vector3d(tangent.y() * std::cos(theta) / sx, tangent.y() * std::sin(theta) / sy,
                  -tangent.x())
             .normalized();
  };
  return part;
}

// A closed can (cylinder about z) of radius r from z0 to z1, sharp rims.
Part Can(double r, double z0, double z1, int segments) {
  return Revolution({{{0, z0}, {r, z0}}, {{r, z0}, {r, z1}}, {{r, z1}, {0, z1}}}, segments);
}

// Box of edge lengths `size` centred at `centre`, faces subdivided into cells of about `edge`.
// Chart: 3×2 cells, face f (+x, −x, +y, −y, +z, −z) in cell (f % 3, f / 3), inset by kInset.
constexpr double kInset = 0.03;

struct BoxFace {
  Vector3d normal, u_axis, v_axis;  // u × v = normal.
  int u_dim, v_dim;
};

const BoxFace kBoxFaces[6] = {
    {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, 1, 2}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}, 2, 1},
    {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}, 2, 0}, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}, 0, 2},
    {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, 0, 1}, {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}, 1, 0},
};

Vector2d BoxUv(int face, double a, double b) {
  const int cx = face % 3, cy = face / 3;
  return Vector2d((cx + kInset + a * (1 - 2 * kInset)) / 3.0,
                  (cy + kInset + b * (1 - 2 * kInset)) / 2.0);
}

Part Box(const Vector3d& size, double edge, const Vector3d& centre = Vector3d::Zero()) {
  std::vector<Vector3d> vertices;
  std::vector<Vector2d> uvs;
  std::vector<Eigen::Vector3i> faces;
  for (int f = 0; f < 6; ++f) {
    const BoxFace& face = kBoxFaces[f];
    const int nu = std::max(1, static_cast<int>(std::lround(size(face.u_dim) / edge)));
    const int nv = std::max(1, static_cast<int>(std::lround(size(face.v_dim) / edge)));
    const int base = static_cast<int>(vertices.size());
    const double half_n = 0.5 * size.dot(face.normal.cwiseAbs());
    for (int j = 0; j <= nv; ++j) {
      for (int i = 0; i <= nu; ++i) {
        const double a = static_cast<double>(i) / nu, b = static_cast<double>(j) / nv;
        vertices.push_back(centre + half_n * face.normal +
                           (a - 0.5) * size(face.u_dim) * face.u_axis +
                           (b - 0.5) * size(face.v_dim) * face.v_axis);
        uvs.push_back(BoxUv(f, a, b));
      }
    }
    for (int j = 0; j < nv; ++j) {
      for (int i = 0; i < nu; ++i) {
        const int a = base + j * (nu + 1) + i, b = a + 1, c = b + nu + 1, d = a + nu + 1;
        AddTriangle(faces, vertices, a, b, c);
        AddTriangle(faces, vertices, a, c, d);
      }
    }
  }
  Part part;
  part.mesh = ToMesh(vertices, uvs, faces);
  part.chart = [size, centre](double u, double v, Vector3d* p, Vector3d* n) {
    const int cx = std::clamp(static_cast<int>(u * 3), 0, 2);
    const int cy = std::clamp(static_cast<int>(v * 2), 0, 1);
    const double a = std::clamp((u * 3 - cx - kInset) / (1 - 2 * kInset), 0.0, 1.0);
    const double b = std::clamp((v * 2 - cy - kInset) / (1 - 2 * kInset), 0.0, 1.0);
    const BoxFace& face = kBoxFaces[cy * 3 + cx];
    *p = centre + 0.5 * size.dot(face.normal.cwiseAbs()) * face.normal +
         (a - 0.5) * size(face.u_dim) * face.u_axis + (b - 0.5) * size(face.v_dim) * face.v_axis;
    *n = face.normal;
  };
  return part;
}

// Pixel rectangle of box face f in a chart of side px.
cv::Rect BoxCell(int px, int face) {
  const Vector2d lo = BoxUv(face, 0, 0), hi = BoxUv(face, 1, 1);
  const int x0 = static_cast<int>(lo.x() * px), x1 = static_cast<int>(hi.x() * px);
  const int y0 = static_cast<int>((1 - hi.y()) * px), y1 = static_cast<int>((1 - lo.y()) * px);
  return cv::Rect(x0, y0, x1 - x0, y1 - y0);
}

double SignedArea(const std::vector<Vector2d>& polygon) {
  double area = 0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Vector2d& a = polygon[i];
    const Vector2d& b = polygon[(i + 1) % polygon.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * area;
}

double Cross2(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

// Ear-clipping triangulation of a simple counter-clockwise polygon; triangles are CCW.
std::vector<Eigen::Vector3i> Triangulate(const std::vector<Vector2d>& polygon) {
  std::vector<int> remaining(polygon.size());
  for (size_t i = 0; i < polygon.size(); ++i) remaining[i] = static_cast<int>(i);
  std::vector<Eigen::Vector3i> triangles;
  while (remaining.size() > 3) {
    bool clipped = false;
    const size_t n = remaining.size();
    for (size_t k = 0; k < n && !clipped; ++k) {
      const int ia = remaining[(k + n - 1) % n], ib = remaining[k], ic = remaining[(k + 1) % n];
      const Vector2d &a = polygon[ia], &b = polygon[ib], &c = polygon[ic];
      if (Cross2(a, b, c) <= 1e-15) continue;  // Reflex or degenerate.
      bool contains = false;
      for (int other : remaining) {
        if (other == ia || other == ib || other == ic) continue;
        const Vector2d& p = polygon[other];
        if (Cross2(a, b, p) >= 0 && Cross2(b, c, p) >= 0 && Cross2(c, a, p) >= 0) {
          contains = true;
          break;
        }
      }
      if (contains) continue;
      triangles.emplace_back(ia, ib, ic);
      remaining.erase(remaining.begin() + static_cast<long>(k));
      clipped = true;
    }
    SYMFM6D_CHECK(clipped, "Triangulate: polygon is not simple (no ear found)");
  }
  triangles.emplace_back(remaining[0], remaining[1], remaining[2]);
  return triangles;
}

// A prism: `polygon` (xy, any orientation, simple) extruded over z in [−t/2, t/2].
// Chart: top cap in [0, .5]×[.5, 1], bottom cap in [.5, 1]×[.5, 1], side wall in [0, 1]×[0, .5]
// (u = perimeter arc length).
Part Extrusion(std::vector<Vector2d> polygon, double thickness) {
  if (SignedArea(polygon) < 0) std::reverse(polygon.begin(), polygon.end());
  const int n = static_cast<int>(polygon.size());
  Vector2d lo = polygon[0], hi = polygon[0];
  for (const Vector2d& p : polygon) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double extent = (hi - lo).maxCoeff();
  std::vector<double> arc(n + 1, 0.0);
  for (int i = 0; i < n; ++i) arc[i + 1] = arc[i] + (polygon[(i + 1) % n] - polygon[i]).norm();
  const double perimeter = arc[n];
  const double h = 0.5 * thickness;
  std::vector<Vector3d> vertices;
  std::vector<Vector2d> uvs;
  std::vector<Eigen::Vector3i> faces;
  const std::vector<Eigen::Vector3i> cap = Triangulate(polygon);
  for (int side = 0; side < 2; ++side) {  // 0: top (+z), 1: bottom (−z).
    const int base = static_cast<int>(vertices.size());
    for (const Vector2d& p : polygon) {
      vertices.emplace_back(p.x(), p.y(), side == 0 ? h : -h);
      const Vector2d ab = (p - lo) / extent;
      uvs.emplace_back(0.5 * side + 0.5 * ab.x(), 0.5 + 0.5 * ab.y());
    }
    for (const Eigen::Vector3i& t : cap) {
      if (side == 0) {
        AddTriangle(faces, vertices, base + t(0), base + t(1), base + t(2));
      } else {
        AddTriangle(faces, vertices, base + t(0), base + t(2), base + t(1));
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    const Vector2d& p = polygon[i];
    const Vector2d& q = polygon[(i + 1) % n];
    const int base = static_cast<int>(vertices.size());
    vertices.emplace_back(p.x(), p.y(), -h);
    vertices.emplace_back(q.x(), q.y(), -h);
    vertices.emplace_back(q.x(), q.y(), h);
    vertices.emplace_back(p.x(), p.y(), h);
    uvs.emplace_back(arc[i] / perimeter, 0.0);
    uvs.emplace_back(arc[i + 1] / perimeter, 0.0);
    uvs.emplace_back(arc[i + 1] / perimeter, 0.5);
    uvs.emplace_back(arc[i] / perimeter, 0.5);
    AddTriangle(faces, vertices, base, base + 1, base + 2);
    AddTriangle(faces, vertices, base, base + 2, base + 3);
  }
  Part part;
  part.mesh = ToMesh(vertices, uvs, faces);
  part.chart = [polygon, arc, lo, extent, h](double u, double v, Vector3d* p, Vector3d* nrm) {
    const int n = static_cast<int>(polygon.size());
    if (v >= 0.5) {
      const int side = u < 0.5 ? 0 : 1;
      const Vector2d q = lo + extent * Vector2d(2 * (u - 0.5 * side), 2 * (v - 0.5));
      *p = Vector3d(q.x(), q.y(), side == 0 ? h : -h);
      *nrm = Vector3d(0, 0, side == 0 ? 1 : -1);
      return;
    }
    const double s = std::clamp(u, 0.0, 1.0) * arc[n];
    int i = static_cast<int>(std::upper_bound(arc.begin(), arc.end(), s) - arc.begin()) - 1;
    i = std::clamp(i, 0, n - 1);
    const Vector2d a = polygon[i], b = polygon[(i + 1) % n];
    const double len = std::max(arc[i + 1] - arc[i], 1e-12);
    const Vector2d q = a + ((s - arc[i]) / len) * (b - a);
    *p = Vector3d(q.x(), q.y(), -h + 2 * h * std::clamp(v / 0.5, 0.0, 1.0));
    *nrm = Vector3d((b - a).y(), -(b - a).x(), 0).normalized();
  };
  return part;
}

// A tube of circular section along `centreline` (n >= 2 points) with radii `radii`, closed by flat
// caps. Chart: u = angle around, v = position along (by point index).
Part Tube(const std::vector<Vector3d>& centreline, const std::vector<double>& radii, int segments) {
  const int n = static_cast<int>(centreline.size());
  SYMFM6D_CHECK(n >= 2 && static_cast<int>(radii.size()) == n, "Tube: bad centreline");
  std::vector<Vector3d> tangents(n), normals(n), binormals(n);
  for (int i = 0; i < n; ++i) {
    tangents[i] =
        (centreline[std::min(i + 1, n - 1)] - centreline[std::max(i - 1, 0)]).normalized();
  }
  Vector3d seed = std::abs(tangents[0].z()) < 0.9 ? Vector3d::UnitZ() : Vector3d::UnitX();
  normals[0] = (seed - seed.dot(tangents[0]) * tangents[0]).normalized();
  for (int i = 1; i < n; ++i) {
    const Vector3d& prev = normals[i - 1];
    normals[i] = (prev - prev.dot(tangents[i]) * tangents[i]).normalized();
  }
  for (int i = 0; i < n; ++i) binormals[i] = tangents[i].cross(normals[i]);
  std::vector<Vector3d> vertices;
  std::vector<Vector2d> uvs;
  std::vector<Eigen::Vector3i> faces;
  const int ring = segments + 1;
  for (int i = 0; i < n; ++i) {
    for (int s = 0; s <= segments; ++s) {
      const double phi = 2 * M_PI * s / segments;
      vertices.push_back(centreline[i] +
                         radii[i] * (std::cos(phi) * normals[i] + std::sin(phi) * binormals[i]));
      uvs.emplace_back(static_cast<double>(s) / segments, static_cast<double>(i) / (n - 1));
    }
  }
  for (int i = 0; i + 1 < n; ++i) {
    for (int s = 0; s < segments; ++s) {
      const int a = i * ring + s, b = a + 1, c = b + ring, d = a + ring;
      AddTriangle(faces, vertices, a, b, c);
      AddTriangle(faces, vertices, a, c, d);
    }
  }
  for (int end = 0; end < 2; ++end) {
    const int i = end == 0 ? 0 : n - 1;
    const int centre = static_cast<int>(vertices.size());
    vertices.push_back(centreline[i]);
    uvs.emplace_back(0.5, end == 0 ? 0.0 : 1.0);
    const int base = static_cast<int>(vertices.size());
    for (int s = 0; s <= segments; ++s) {
      vertices.push_back(vertices[i * ring + s]);
      uvs.push_back(uvs[i * ring + s]);
    }
    for (int s = 0; s < segments; ++s) {
      if (end == 0) {
        AddTriangle(faces, vertices, centre, base + s + 1, base + s);
      } else {
        AddTriangle(faces, vertices, centre, base + s, base + s + 1);
      }
    }
  }
  Part part;
  part.mesh = ToMesh(vertices, uvs, faces);
  part.chart = [centreline, radii, normals, binormals](double u, double v, Vector3d* p,
                                                       Vector3d* nrm) {
    const int n = static_cast<int>(centreline.size());
    const double t = std::clamp(v, 0.0, 1.0) * (n - 1);
    const int i = std::min(static_cast<int>(t), n - 2);
    const double f = t - i;
    const Vector3d c = (1 - f) * centreline[i] + f * centreline[i + 1];
    const double r = (1 - f) * radii[i] + f * radii[i + 1];
    const Vector3d nn = ((1 - f) * normals[i] + f * normals[i + 1]).normalized();
    const Vector3d bb = ((1 - f) * binormals[i] + f * binormals[i + 1]).normalized();
    const double phi = 2 * M_PI * u;
    *nrm = (std::cos(phi) * nn + std::sin(phi) * bb).normalized();
    *p = c + r * *nrm;
  };
  return part;
}

// Points on a circular arc in the plane spanned by e1, e2 about `centre`.
std::vector<Vector3d> Arc(const Vector3d& centre,
                          double radius,
                          const Vector3d& e1,
                          const Vector3d& e2,
                          double from_rad,
                          double to_rad,
                          int n) {
  std::vector<Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double a = from_rad + (to_rad - from_rad) * i / (n - 1);
    points.push_back(centre + radius * (std::cos(a) * e1 + std::sin(a) * e2));
  }
  return points;
}

// Draws `text` centred in `rect`, scaled to fit.
void DrawText(cv::Mat& image,
              const cv::Rect& rect,
              const std::string& text,
              const Colour& colour,
              double fill = 0.85) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, 1.0, 2, &baseline);
  const double scale = fill * std::min(rect.width / static_cast<double>(size.width),
                                       rect.height / static_cast<double>(size.height + baseline));
  const int thickness = std::max(1, static_cast<int>(std::lround(2 * scale)));
  const cv::Size scaled =
      cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, scale, thickness, &baseline);
  const cv::Point origin(rect.x + (rect.width - scaled.width) / 2,
                         rect.y + (rect.height + scaled.height) / 2);
  cv::putText(image, text, origin, cv::FONT_HERSHEY_DUPLEX, scale, cv::Scalar(colour), thickness,
              cv::LINE_AA);
}

// A printed label: text in a band across the chart, rows [y0, y1) as fractions of the side, and a
// few logo shapes, so that the label has a front and breaks the shape's symmetry.
DecorateFn Label(const std::string& text,
                 double y0,
                 double y1,
                 const Colour& ink,
                 const Colour& logo,
                 double x0 = 0.05,
                 double x1 = 0.6) {
  return [=](cv::Mat& chart) {
    const int w = chart.cols, h = chart.rows;
    const cv::Rect band(static_cast<int>(x0 * w), static_cast<int>(y0 * h),
                        static_cast<int>((x1 - x0) * w), static_cast<int>((y1 - y0) * h));
    DrawText(chart, band, text, ink);
    const int r = std::max(3, static_cast<int>(0.25 * band.height));
    cv::circle(chart, cv::Point(static_cast<int>((x1 + 0.1) * w), band.y + band.height / 2), r,
               cv::Scalar(logo), cv::FILLED, cv::LINE_AA);
    cv::rectangle(chart,
                  cv::Rect(static_cast<int>((x1 + 0.2) * w), band.y + band.height / 4,
                           static_cast<int>(0.1 * w), std::max(2, band.height / 2)),
                  cv::Scalar(ink), cv::FILLED);
  };
}

// Decorates the four large faces of a box with the text on the two largest faces.
DecorateFn BoxLabel(const Vector3d& size,
                    const std::string& text,
                    const Colour& ink,
                    const Colour& logo) {
  // The two largest faces: those whose normal is along the smallest dimension.
  int smallest = 0;
  size.minCoeff(&smallest);
  return [=](cv::Mat& chart) {
    const int px = chart.cols;
    for (int f = 0; f < 6; ++f) {
      const cv::Rect cell = BoxCell(px, f);
      if (std::abs(kBoxFaces[f].normal(smallest)) > 0.5) {
        const cv::Rect band(cell.x + cell.width / 10, cell.y + cell.height / 3, cell.width * 8 / 10,
                            cell.height / 3);
        DrawText(chart, band, f % 2 == 0 ? text : text + "!", ink);
        cv::circle(chart, cv::Point(cell.x + cell.width / 4, cell.y + cell.height * 4 / 5),
                   std::max(2, cell.width / 10), cv::Scalar(logo), cv::FILLED, cv::LINE_AA);
      } else {
        cv::rectangle(chart,
                      cv::Rect(cell.x, cell.y + cell.height / 5, cell.width / 3, cell.height / 6),
                      cv::Scalar(logo), cv::FILLED);
      }
    }
  };
}

// Bakes every part's chart into one texture (the parts side by side) and merges the parts; then
// moves the origin to the bounding-box centre.
Mesh Assemble(std::vector<Part> parts, int px) {
  const int k_parts = static_cast<int>(parts.size());
  const double margin = 2.0 / px;
  Mesh mesh;
  mesh.texture = cv::Mat(px, k_parts * px, CV_8UC3, cv::Scalar(128, 128, 128));
  int num_vertices = 0, num_faces = 0;
  for (Part& part : parts) {
    ComputeVertexNormals(part.mesh);
    num_vertices += part.mesh.num_vertices();
    num_faces += part.mesh.num_faces();
  }
  mesh.vertices.resize(3, num_vertices);
  mesh.normals.resize(3, num_vertices);
  mesh.uvs.resize(2, num_vertices);
  mesh.faces.resize(3, num_faces);
  int v0 = 0, f0 = 0;
  for (int k = 0; k < k_parts; ++k) {
    Part& part = parts[k];
    cv::Mat cell = mesh.texture(cv::Rect(k * px, 0, px, px));
    for (int y = 0; y < px; ++y) {
      for (int x = 0; x < px; ++x) {
        const double u = std::clamp(((x + 0.5) / px - margin) / (1 - 2 * margin), 0.0, 1.0);
        const double v = std::clamp(1 - ((y + 0.5) / px - margin) / (1 - 2 * margin), 0.0, 1.0);
        Vector3d p, n;
        part.chart(u, v, &p, &n);
        cell.at<Colour>(y, x) = part.colour(p, n);
      }
    }
    if (part.decorate) part.decorate(cell);
    const int nv = part.mesh.num_vertices(), nf = part.mesh.num_faces();
    mesh.vertices.middleCols(v0, nv) = part.mesh.vertices;
    mesh.normals.middleCols(v0, nv) = part.mesh.normals;
    for (int i = 0; i < nv; ++i) {
      mesh.uvs(0, v0 + i) = (k + margin + part.mesh.uvs(0, i) * (1 - 2 * margin)) / k_parts;
      mesh.uvs(1, v0 + i) = margin + part.mesh.uvs(1, i) * (1 - 2 * margin);
    }
    mesh.faces.middleCols(f0, nf) = part.mesh.faces.array() + v0;
    v0 += nv;
    f0 += nf;
  }
  mesh = CompactVertices(mesh);
  const Vector3d centre = ComputeBoundingBox(mesh).centre();
  mesh.vertices.colwise() -= centre;
  mesh.Check("Assemble");
  return mesh;
}

Part WithLook(Part part, ColourFn colour, DecorateFn decorate = nullptr) {
  part.colour = std::move(colour);
  part.decorate = std::move(decorate);
  return part;
}

ColourFn Solid(const Colour& colour) {
  return [colour](const Vector3d&, const Vector3d&) { return colour; };
}

// A labelled can: metal caps, a coloured label band on the side with two colours split at
// z_split, and a printed logo patch at one angle (breaks the rotational symmetry).
ColourFn CanLook(double r, double h, const Colour& upper, const Colour& lower, double z_split) {
  return [=](const Vector3d& p, const Vector3d& n) {
    const Colour metal = Bgr(190, 190, 195);
    if (std::abs(n.z()) > 0.7) {
      const double rr = std::hypot(p.x(), p.y()) / r;
      if (rr > 0.85) return Bgr(150, 150, 155);
      // The lid (top only) has a groove and a pull tab.
      if (n.z() > 0 &&
          (std::abs(rr - 0.62) < 0.08 || (p.x() > 0.2 * r && std::abs(p.y()) < 0.15 * r))) {
        return Bgr(110, 110, 115);
      }
      return metal;
    }
    if (std::abs(p.z()) > 0.45 * h) return metal;
    // A panel over a third of the circumference (nutrition facts), off-centre in height, and a
    // logo patch.
    const double angle = std::atan2(p.y(), p.x());
    if (angle > 0.2 && angle < 2.3 && p.z() > -0.35 * h && p.z() < 0.1 * h) {
      return Bgr(235, 200, 60);
    }
    if (angle > 2.2 && angle < 2.9 && std::abs(p.z()) < 0.2 * h) return Bgr(250, 220, 40);
    return p.z() > z_split ? upper : lower;
  };
}

// Adds a printed panel over the angles [a0, a1] (radians about z) and heights [z0, z1].
ColourFn WithPanel(ColourFn base, double a0, double a1, double z0, double z1, const Colour& c) {
  return [=](const Vector3d& p, const Vector3d& n) {
    const double angle = std::atan2(p.y(), p.x());
    if (angle > a0 && angle < a1 && p.z() > z0 && p.z() < z1 && std::abs(n.z()) < 0.9) return c;
    return base(p, n);
  };
}

struct Builder {
  BuiltinOptions options;

  // `scale` resizes the finished model (after the texture is baked, so the print scales along).
  BuiltinObject Make(int id,
                     const std::string& name,
                     double ycb_diameter_mm,
                     std::vector<Part> parts,
                     geometry::ObjectSymmetry symmetry = geometry::ObjectSymmetry(),
                     double scale = 1.0) const {
    BuiltinObject object;
    object.id = id;
    object.name = name;
    object.mesh = Assemble(std::move(parts), options.texture_size);
    object.mesh.vertices *= scale;
    object.symmetry = std::move(symmetry);
    object.ycb_diameter_mm = ycb_diameter_mm;
    return object;
  }

  BuiltinObject LabelledCan(int id,
                            const std::string& name,
                            double diameter_mm,
                            double r,
                            double h,
                            const std::string& text,
                            const Colour& upper,
                            const Colour& lower,
                            double split) const {
    const Colour ink = Bgr(255, 255, 255);
    return Make(
        id, name, diameter_mm,
        {WithLook(Can(r, -h / 2, h / 2, options.segments), CanLook(r, h, upper, lower, split),
                  Label(text, 0.44, 0.5, ink, Bgr(20, 20, 20)))});
  }

  BuiltinObject LabelledBox(int id,
                            const std::string& name,
                            double diameter_mm,
                            const Vector3d& size,
                            const std::string& text,
                            const Colour& base,
                            const Colour& band,
                            const Colour& ink) const {
    // A band in the upper half and a stripe at one end: no rotation maps the print onto itself.
    ColourFn look = [=](const Vector3d& p, const Vector3d&) {
      if (p.x() > 0.3 * size.x()) return ink;
      return std::abs(p.z() - 0.25 * size.z()) < 0.12 * size.z() ? band : base;
    };
    return Make(id, name, diameter_mm,
                {WithLook(Box(size, options.box_edge), look, BoxLabel(size, text, ink, band))});
  }
};

geometry::ObjectSymmetry SquarePrismGroup(const Vector3d& axis, const Vector3d& perpendicular) {
  geometry::ObjectSymmetry symmetry;
  symmetry.AddRotational({axis, Vector3d::Zero(), 4});
  const Vector3d other = axis.cross(perpendicular);
  for (const Vector3d& flip :
       {perpendicular, other, Vector3d(perpendicular + other), Vector3d(perpendicular - other)}) {
    symmetry.discrete.push_back(Rigid3d::AxisAngle(flip, M_PI));
  }
  return symmetry;
}

// The clamp outline (mm), mirror-symmetric about x = 0, long axis y.
std::vector<Vector2d> ClampOutline(double scale_m_per_mm) {
  const std::vector<Vector2d> right = {{0, 88},   {10, 85},  {14, 78},  {12, 40},
                                       {20, 10},  {38, -40}, {46, -74}, {34, -82},
                                       {18, -48}, {5, -15},  {0, -15}};
  std::vector<Vector2d> outline = right;
  for (int i = static_cast<int>(right.size()) - 2; i >= 1; --i) {
    outline.emplace_back(-right[i].x(), right[i].y());
  }
  for (Vector2d& p : outline) p *= scale_m_per_mm;
  return outline;
}

BuiltinObject Clamp(const Builder& b,
                    int id,
                    const std::string& name,
                    double diameter_mm,
                    double scale,
                    double thickness) {
  const double s = scale * 1e-3;
  ColourFn look = [s](const Vector3d& p, const Vector3d&) {
    if (p.y() > 30 * s) return Bgr(30, 30, 35);  // Black jaws.
    const double stripe = std::fmod(std::abs(p.x()) / (6 * s) + 100.0, 2.0);
    return stripe < 1.6 ? Bgr(240, 120, 20) : Bgr(200, 90, 10);
  };
  geometry::ObjectSymmetry symmetry;
  symmetry.AddRotational({Vector3d::UnitY(), Vector3d::Zero(), 2});
  return b.Make(id, name, diameter_mm, {WithLook(Extrusion(ClampOutline(s), thickness), look)},
                symmetry);
}

}  // namespace

std::vector<BuiltinObject> BuiltinObjects(const BuiltinOptions& options) {
  SYMFM6D_CHECK(options.segments >= 8, "BuiltinOptions.segments must be >= 8");
  SYMFM6D_CHECK(options.texture_size >= 32, "BuiltinOptions.texture_size must be >= 32");
  SYMFM6D_CHECK(options.box_edge > 0, "BuiltinOptions.box_edge must be > 0");
  const Builder b{options};
  const int seg = options.segments;
  std::vector<BuiltinObject> objects;

  // 1-9, 10: cans and boxes with printed labels.
  objects.push_back(b.LabelledCan(1, "002_master_chef_can", 172.063, 0.051, 0.139, "MASTER CHEF",
                                  Bgr(30, 60, 160), Bgr(30, 60, 160), 0.0));
  objects.push_back(b.LabelledBox(2, "003_cracker_box", 269.573, Vector3d(0.158, 0.060, 0.210),
                                  "CRACKERS", Bgr(200, 30, 30), Bgr(250, 210, 40),
                                  Bgr(255, 255, 255)));
  objects.push_back(b.LabelledBox(3, "004_sugar_box", 198.377, Vector3d(0.089, 0.038, 0.173),
                                  "SUGAR", Bgr(245, 230, 90), Bgr(240, 240, 240),
                                  Bgr(30, 60, 160)));
  objects.push_back(b.LabelledCan(4, "005_tomato_soup_can", 120.543, 0.033, 0.101, "SOUP",
                                  Bgr(200, 20, 30), Bgr(240, 240, 240), 0.0));
  {  // 5: mustard bottle, elliptic body, offset nozzle.
    Part body = Revolution({{{0, 0},
                             {0.047, 0},
                             {0.05, 0.02},
                             {0.05, 0.13},
                             {0.035, 0.155},
                             {0.014, 0.16},
                             {0.014, 0.175},
                             {0, 0.175}}},
                           seg, 1.0, 0.62);
    Part nozzle = Can(0.006, 0.0, 0.03, seg / 2);
    TransformPart(nozzle, Rigid3d::AxisAngle(Vector3d::UnitY(), 0.5, Vector3d::Zero()));
    TransformPart(nozzle,
                  Rigid3d::Unchecked(Eigen::Matrix3d::Identity(), Vector3d(0.004, 0, 0.17)));
    ColourFn yellow = [](const Vector3d& p, const Vector3d&) {
      return p.z() > 0.15 ? Bgr(240, 200, 20) : Bgr(250, 215, 30);
    };
    objects.push_back(
        b.Make(5, "006_mustard_bottle", 196.463,
               {WithLook(body, WithPanel(yellow, -0.9, 0.9, 0.03, 0.12, Bgr(240, 240, 230)),
                         Label("MUSTARD", 0.45, 0.55, Bgr(200, 20, 20), Bgr(30, 60, 160))),
                WithLook(nozzle, Solid(Bgr(230, 60, 20)))},
               {}, 0.945));
  }
  objects.push_back(b.LabelledCan(6, "007_tuna_fish_can", 89.797, 0.042, 0.032, "TUNA",
                                  Bgr(40, 90, 180), Bgr(40, 90, 180), 0.0));
  objects.push_back(b.LabelledBox(7, "008_pudding_box", 142.543, Vector3d(0.109, 0.035, 0.085),
                                  "PUDDING", Bgr(110, 70, 40), Bgr(240, 240, 240),
                                  Bgr(250, 250, 250)));
  objects.push_back(b.LabelledBox(8, "009_gelatin_box", 114.053, Vector3d(0.084, 0.028, 0.072),
                                  "GELATIN", Bgr(210, 30, 60), Bgr(255, 255, 255),
                                  Bgr(250, 250, 250)));
  objects.push_back(b.LabelledBox(9, "010_potted_meat_can", 129.540, Vector3d(0.102, 0.052, 0.060),
                                  "MEAT", Bgr(30, 60, 160), Bgr(250, 220, 40), Bgr(250, 250, 250)));
  {  // 10: banana, a tapered tube along an arc with a thin stem end.
    const int n = 24;
    const std::vector<Vector3d> line =
        Arc(Vector3d::Zero(), 0.125, Vector3d::UnitX(), Vector3d::UnitY(), 0.45, 0.45 + 1.75, n);
    std::vector<double> radii;
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / (n - 1);
      radii.push_back(0.004 + 0.015 * std::pow(std::sin(M_PI * std::pow(t, 0.7)), 0.6));
    }
    DecorateFn ends = [](cv::Mat& chart) {
      const int h = chart.rows;
      chart(cv::Rect(0, h - h / 12, chart.cols, h / 12)).setTo(cv::Scalar(Bgr(90, 70, 30)));
      chart(cv::Rect(0, 0, chart.cols, h / 40 + 1)).setTo(cv::Scalar(Bgr(40, 30, 20)));
      for (int k = 0; k < 6; ++k) {
        cv::circle(chart, cv::Point(chart.cols * (k + 1) / 8, h * (k + 2) / 9), 3 + k,
                   cv::Scalar(Bgr(120, 90, 30)), cv::FILLED);
      }
    };
    objects.push_back(
        b.Make(10, "011_banana", 197.796,
               {WithLook(Tube(line, radii, seg / 2), Solid(Bgr(240, 210, 60)), ends)}));
  }
  {  // 11: pitcher base, body of revolution with a handle and a spout.
    Part body = Revolution({{{0, 0},
                             {0.06, 0},
                             {0.075, 0.07},
                             {0.072, 0.15},
                             {0.052, 0.215},
                             {0.058, 0.235},
                             {0, 0.235}}},
                           seg);
    Part handle = Tube(Arc(Vector3d(-0.07, 0, 0.13), 0.055, Vector3d::UnitZ(), -Vector3d::UnitX(),
                           -0.2, M_PI + 0.2, 16),
                       std::vector<double>(16, 0.011), seg / 2);
    Part spout = Box(Vector3d(0.05, 0.03, 0.02), options.box_edge, Vector3d(0.08, 0, 0.225));
    objects.push_back(b.Make(
        11, "019_pitcher_base", 259.534,
        {WithLook(body,
                  WithPanel(Solid(Bgr(40, 110, 200)), 0.3, 2.0, 0.02, 0.12, Bgr(230, 230, 230)),
                  Label("PITCHER", 0.3, 0.4, Bgr(255, 255, 255), Bgr(20, 20, 20))),
         WithLook(handle, Solid(Bgr(30, 90, 170))), WithLook(spout, Solid(Bgr(40, 110, 200)))},
        {}, 0.9));
  }
  {  // 12: bleach cleanser, elliptic bottle with an offset cap.
    Part body =
        Revolution({{{0, 0}, {0.05, 0}, {0.052, 0.17}, {0.03, 0.2}, {0, 0.2}}}, seg, 1.0, 0.65);
    Part cap = Can(0.014, 0.19, 0.235, seg / 2);
    TransformPart(cap, Rigid3d::Unchecked(Eigen::Matrix3d::Identity(), Vector3d(0.018, 0, 0)));
    objects.push_back(b.Make(
        12, "021_bleach_cleanser", 259.566,
        {WithLook(body,
                  WithPanel(Solid(Bgr(245, 245, 240)), -1.0, 1.0, 0.03, 0.15, Bgr(40, 90, 200)),
                  Label("BLEACH", 0.4, 0.5, Bgr(30, 60, 200), Bgr(200, 30, 30))),
         WithLook(cap, Solid(Bgr(230, 60, 40)))},
        {}, 1.043));
  }
  {  // 13: bowl, continuous symmetry about z.
    std::vector<Vector2d> outer = {{0, 0}, {0.035, 0}};
    for (int i = 1; i <= 10; ++i) {
      const double a = 0.5 * M_PI * i / 10;
      outer.emplace_back(0.035 + 0.046 * std::sin(a), 0.055 * (1 - std::cos(a)));
    }
    std::vector<Vector2d> inner;
    for (int i = 10; i >= 1; --i) {
      const double a = 0.5 * M_PI * i / 10;
      inner.emplace_back(0.035 + 0.042 * std::sin(a), 0.004 + 0.051 * (1 - std::cos(a)));
    }
    inner.emplace_back(0.033, 0.004);
    inner.emplace_back(0, 0.004);
    ColourFn red = [](const Vector3d& p, const Vector3d&) {
      const double r = std::hypot(p.x(), p.y());
      return r > 0.074 ? Bgr(170, 20, 25) : Bgr(200, 30, 35);
    };
    geometry::ObjectSymmetry symmetry;
    symmetry.continuous.push_back({Vector3d::UnitZ(), Vector3d::Zero()});
    objects.push_back(
        b.Make(13, "024_bowl", 161.922,
               {WithLook(Revolution({outer, {{0.081, 0.055}, {0.077, 0.055}}, inner}, seg), red)},
               symmetry));
  }
  {  // 14: mug, a cup with a handle.
    Part cup = Revolution({{{0, 0}, {0.037, 0}},
                           {{0.037, 0}, {0.037, 0.08}},
                           {{0.037, 0.08}, {0.033, 0.08}},
                           {{0.033, 0.08}, {0.033, 0.006}, {0, 0.006}}},
                          seg);
    Part handle = Tube(
        Arc(Vector3d(0.035, 0, 0.04), 0.024, -Vector3d::UnitZ(), Vector3d::UnitX(), 0.0, M_PI, 16),
        std::vector<double>(16, 0.006), seg / 2);
    ColourFn red = [](const Vector3d& p, const Vector3d& n) {
      // White inside (and on the inner bottom), red outside.
      const bool inside = std::hypot(p.x(), p.y()) < 0.0345 && (p.z() > 0.003 || n.z() > 0.5);
      return inside ? Bgr(235, 235, 230) : Bgr(200, 40, 40);
    };
    objects.push_back(
        b.Make(14, "025_mug", 124.990,
               {WithLook(cup, WithPanel(red, 0.6, 2.6, 0.02, 0.065, Bgr(240, 240, 240)),
                         Label("MUG", 0.2, 0.3, Bgr(20, 20, 20), Bgr(30, 60, 200), 0.1, 0.4)),
                WithLook(handle, Solid(Bgr(200, 40, 40)))},
               {}, 1.112));
  }
  {  // 15: power drill: body along x, chuck, handle and battery.
    Part body = Can(0.03, -0.07, 0.07, seg);
    TransformPart(body, Rigid3d::AxisAngle(Vector3d::UnitY(), M_PI / 2));
    Part chuck = Can(0.014, 0.07, 0.1, seg / 2);
    TransformPart(chuck, Rigid3d::AxisAngle(Vector3d::UnitY(), M_PI / 2));
    Part handle = Box(Vector3d(0.035, 0.04, 0.09), options.box_edge, Vector3d(-0.025, 0, -0.07));
    Part battery = Box(Vector3d(0.08, 0.075, 0.03), options.box_edge, Vector3d(-0.02, 0, -0.13));
    objects.push_back(b.Make(
        15, "035_power_drill", 226.170,
        {WithLook(body, Solid(Bgr(40, 40, 45)),
                  Label("DRILL", 0.3, 0.45, Bgr(250, 210, 30), Bgr(200, 30, 30))),
         WithLook(chuck, Solid(Bgr(120, 120, 120))), WithLook(handle, Solid(Bgr(30, 30, 30))),
         WithLook(battery, Solid(Bgr(250, 200, 30)))},
        {}, 0.988));
  }
  {  // 16: wood block, square prism 90×90×200 mm: the 8 rotations of its group.
    ColourFn wood = [](const Vector3d& p, const Vector3d&) {
      const double r = std::hypot(p.x(), p.y());
      const double ring =
          0.5 + 0.5 * std::sin(2 * M_PI * r / 0.006 + 2 * std::sin(p.z() * p.z() * 300));
      return Mix(Bgr(200, 150, 95), Bgr(150, 100, 55), ring);
    };
    const Vector3d size(0.09, 0.09, 0.2);
    objects.push_back(b.Make(16, "036_wood_block", 237.299,
                             {WithLook(Box(size, options.box_edge), wood)},
                             SquarePrismGroup(Vector3d::UnitZ(), Vector3d::UnitX())));
  }
  {  // 17: scissors, an asymmetric extruded outline.
    std::vector<Vector2d> outline = {{112, 1},    {20, 9},    {-20, 14},  {-40, 40}, {-75, 45},
                                     {-95, 25},   {-70, 10},  {-50, 5},   {-55, -5}, {-85, -20},
                                     {-100, -50}, {-60, -55}, {-30, -20}, {20, -8},  {112, -1}};
    for (Vector2d& p : outline) p *= 0.935e-3;
    ColourFn look = [](const Vector3d& p, const Vector3d&) {
      if (p.x() > -0.02) return Bgr(200, 200, 205);            // Blades.
      return p.y() > 0 ? Bgr(30, 30, 35) : Bgr(240, 120, 20);  // Two handles, two colours.
    };
    objects.push_back(
        b.Make(17, "037_scissors", 203.973, {WithLook(Extrusion(outline, 0.008), look)}));
  }
  {  // 18: large marker, body, cap and tip; a printed label breaks the symmetry.
    Part marker =
        Revolution({{{0, -0.06}, {0.0095, -0.06}},
                    {{0.0095, -0.06}, {0.0095, 0.04}},
                    {{0.0095, 0.04}, {0.0085, 0.04}, {0.0085, 0.055}, {0.004, 0.06}, {0, 0.06}}},
                   seg);
    ColourFn look = [](const Vector3d& p, const Vector3d&) {
      if (p.z() > 0.035 || p.z() < -0.055) return Bgr(25, 25, 30);
      const double angle = std::atan2(p.y(), p.x());
      return angle > 0 && angle < 1.8 ? Bgr(30, 30, 35) : Bgr(245, 245, 245);
    };
    objects.push_back(
        b.Make(18, "040_large_marker", 121.365,
               {WithLook(marker, look,
                         Label("EXPO", 0.3, 0.45, Bgr(20, 20, 20), Bgr(30, 60, 200), 0.05, 0.4))}));
  }
  objects.push_back(Clamp(b, 19, "051_large_clamp", 174.746, 0.993, 0.03));
  objects.push_back(Clamp(b, 20, "052_extra_large_clamp", 217.094, 1.24, 0.036));
  {  // 21: foam brick 50×75×50 mm, long axis y: the 8 rotations of a square prism.
    ColourFn foam = [](const Vector3d& p, const Vector3d&) {
      // Noise on coordinates canonical under the group (|y| and the sorted |x|, |z|).
      const double a = std::max(std::abs(p.x()), std::abs(p.z()));
      const double c = std::min(std::abs(p.x()), std::abs(p.z()));
      const double noise = Hash01(std::lround(a / 0.002), std::lround(c / 0.002),
                                  std::lround(std::abs(p.y()) / 0.002));
      return Mix(Bgr(210, 40, 40), Bgr(160, 25, 30), noise);
    };
    objects.push_back(
        b.Make(21, "061_foam_brick", 102.903,
               {WithLook(Box(Vector3d(0.05, 0.075, 0.05), options.box_edge / 2), foam)},
               SquarePrismGroup(Vector3d::UnitY(), Vector3d::UnitX())));
  }
  return objects;
}

std::vector<BuiltinObject> ExtraSymmetricObjects(const BuiltinOptions& options) {
  const Builder b{options};
  std::vector<BuiltinObject> objects;
  {
    const double r = 0.035, h = 0.1;
    ColourFn look = [=](const Vector3d& p, const Vector3d& n) {
      if (std::abs(n.z()) > 0.7) return Bgr(180, 180, 185);
      return std::abs(p.z()) < 0.2 * h ? Bgr(30, 140, 60) : Bgr(200, 200, 205);
    };
    geometry::ObjectSymmetry symmetry;
    symmetry.continuous.push_back({Vector3d::UnitZ(), Vector3d::Zero()});
    symmetry.discrete.push_back(Rigid3d::AxisAngle(Vector3d::UnitX(), M_PI));
    objects.push_back(b.Make(22, "plain_can", 0,
                             {WithLook(Can(r, -h / 2, h / 2, options.segments), look)}, symmetry));
  }
  {
    const Vector3d size(0.08, 0.05, 0.12);
    ColourFn look = [](const Vector3d& p, const Vector3d& n) {
      const Vector3d a = n.cwiseAbs();
      const Colour base = a.x() > 0.5   ? Bgr(60, 120, 200)
                          : a.y() > 0.5 ? Bgr(230, 230, 230)
                                        : Bgr(60, 160, 80);
      return std::abs(p.z()) < 0.01 ? Bgr(20, 20, 20) : base;
    };
    geometry::ObjectSymmetry symmetry;
    for (int axis = 0; axis < 3; ++axis) {
      symmetry.discrete.push_back(Rigid3d::AxisAngle(Vector3d::Unit(axis), M_PI));
    }
    objects.push_back(
        b.Make(23, "plain_box", 0, {WithLook(Box(size, options.box_edge), look)}, symmetry));
  }
  {
    std::vector<Vector2d> hexagon;
    for (int k = 0; k < 6; ++k) {
      hexagon.emplace_back(0.03 * std::cos(k * M_PI / 3), 0.03 * std::sin(k * M_PI / 3));
    }
    ColourFn look = [](const Vector3d& p, const Vector3d&) {
      const double r = std::hypot(p.x(), p.y());
      return r < 0.012 ? Bgr(60, 60, 60) : Bgr(170, 170, 175);
    };
    geometry::ObjectSymmetry symmetry;
    symmetry.AddRotational({Vector3d::UnitZ(), Vector3d::Zero(), 6});
    for (int k = 0; k < 6; ++k) {
      symmetry.discrete.push_back(
          Rigid3d::AxisAngle(Vector3d(std::cos(k * M_PI / 6), std::sin(k * M_PI / 6), 0), M_PI));
    }
    objects.push_back(
        b.Make(24, "hex_prism", 0, {WithLook(Extrusion(hexagon, 0.02), look)}, symmetry));
  }
  return objects;
}

BuiltinObject BuiltinObjectById(int id, const BuiltinOptions& options) {
  std::vector<BuiltinObject> objects =
      id >= 22 ? ExtraSymmetricObjects(options) : BuiltinObjects(options);
  for (BuiltinObject& object : objects) {
    if (object.id == id) return std::move(object);
  }
  SYMFM6D_THROW("BuiltinObjectById: unknown object id ", id, " (built-in ids are 1..24)");
}

}  // namespace symfm6d::mesh
