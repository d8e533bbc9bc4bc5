#include "symfm6d/render/rasterizer.h"

#include "symfm6d/core/check.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace symfm6d::render {
namespace {

// Sub-pixel precision of the fixed-point edge functions: 1/256 pixel.
constexpr int kSubpixelBits = 8;
constexpr double kSubpixel = 1 << kSubpixelBits;
// Projected coordinates beyond this (pixels) are dropped instead of overflowing int64 products.
constexpr double kMaxCoordinate = 1 << 20;

// The buffers one rasterization writes into: a rectangle of the image starting at (x0, y0).
struct Canvas {
  int x0 = 0, y0 = 0, width = 0, height = 0;
  float* z = nullptr;           // width·height, +inf where empty.
  int32_t* instance = nullptr;  // Optional: instance index of the nearest fragment.
  int32_t* face = nullptr;      // Optional: face index of the nearest fragment.
  float* bary = nullptr;        // Optional: 2 per pixel, barycentrics b1, b2 of the original face.
};

struct ClipVertex {
  Eigen::Vector3d p;     // Camera frame, metres.
  Eigen::Vector3d bary;  // Barycentric coordinates with respect to the original face.
};

// Clips the triangle against z >= near; returns the number of polygon vertices (0, 3 or 4).
int ClipNear(const ClipVertex in[3], double near, ClipVertex out[4]) {
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const ClipVertex& a = in[i];
    const ClipVertex& b = in[(i + 1) % 3];
    const bool a_in = a.p.z() >= near;
    const bool b_in = b.p.z() >= near;
    if (a_in) out[n++] = a;
    if (a_in != b_in) {
      const double t = (near - a.p.z()) / (b.p.z() - a.p.z());
      out[n].p = a.p + t * (b.p - a.p);
      out[n].p.z() = near;
      out[n].bary = a.bary + t * (b.bary - a.bary);
      ++n;
    }
  }
  return n;
}

struct ScreenVertex {
  int64_t x = 0, y = 0;  // Fixed point, kSubpixel per pixel.
  double iz = 0;         // 1 / camera z.
  Eigen::Vector3d bary;
};

bool EdgeOwnsTies(int64_t dx, int64_t dy) { return dy > 0 || (dy == 0 && dx < 0); }

// Which faces a rasterization skips.
enum class Cull { kNone, kBack, kFront };

void RasterTriangle(ScreenVertex v0,
                    ScreenVertex v1,
                    ScreenVertex v2,
                    Cull cull,
                    int instance_index,
                    int face_index,
                    const Canvas& canvas) {
  int64_t area = (v1.x - v0.x) * (v2.y - v0.y) - (v2.x - v0.x) * (v1.y - v0.y);
  if (area == 0) return;
  // Front faces (outward normal towards the camera) have negative area in y-down pixels.
  if (area > 0 && cull == Cull::kBack) return;
  if (area < 0 && cull == Cull::kFront) return;
  if (area < 0) {
    std::swap(v1, v2);
    area = -area;
  }
  const int64_t xmin = std::min({v0.x, v1.x, v2.x}), xmax = std::max({v0.x, v1.x, v2.x});
  const int64_t ymin = std::min({v0.y, v1.y, v2.y}), ymax = std::max({v0.y, v1.y, v2.y});
  // Pixel centres at integer coordinates: the first pixel >= the minimum.
  const int64_t s = static_cast<int64_t>(kSubpixel);
  int px0 = static_cast<int>((xmin + s - 1) >> kSubpixelBits);
  int px1 = static_cast<int>(xmax >> kSubpixelBits);
  int py0 = static_cast<int>((ymin + s - 1) >> kSubpixelBits);
  int py1 = static_cast<int>(ymax >> kSubpixelBits);
  px0 = std::max(px0, canvas.x0);
  py0 = std::max(py0, canvas.y0);
  px1 = std::min(px1, canvas.x0 + canvas.width - 1);
  py1 = std::min(py1, canvas.y0 + canvas.height - 1);
  if (px0 > px1 || py0 > py1) return;

  // Edge function of edge a→b at p: (bx − ax)(py − ay) − (by − ay)(px − ax); weight of the
  // opposite vertex = E / area.
  struct Edge {
    int64_t a, b, c;  // E(p) = a·px + b·py + c.
    int64_t bias;     // 0 when the edge owns ties, 1 otherwise: covered iff E − bias >= 0.
  };
  auto make_edge = [](const ScreenVertex& a, const ScreenVertex& b) {
    const int64_t dx = b.x - a.x, dy = b.y - a.y;
    return Edge{-dy, dx, dy * a.x - dx * a.y, EdgeOwnsTies(dx, dy) ? 0 : 1};
  };
  const Edge e12 = make_edge(v1, v2);  // Weight of v0.
  const Edge e20 = make_edge(v2, v0);  // Weight of v1.
  const Edge e01 = make_edge(v0, v1);  // Weight of v2.
  const double inv_area = 1.0 / static_cast<double>(area);
  const bool fragments = canvas.instance != nullptr;

  for (int py = py0; py <= py1; ++py) {
    const int64_t fy = static_cast<int64_t>(py) * s;
    const int64_t fx0 = static_cast<int64_t>(px0) * s;
    int64_t w0 = e12.a * fx0 + e12.b * fy + e12.c;
    int64_t w1 = e20.a * fx0 + e20.b * fy + e20.c;
    int64_t w2 = e01.a * fx0 + e01.b * fy + e01.c;
    const int64_t step0 = e12.a * s, step1 = e20.a * s, step2 = e01.a * s;
    const size_t row = static_cast<size_t>(py - canvas.y0) * canvas.width;
    for (int px = px0; px <= px1; ++px, w0 += step0, w1 += step1, w2 += step2) {
      if ((w0 - e12.bias) < 0 || (w1 - e20.bias) < 0 || (w2 - e01.bias) < 0) continue;
      const double l0 = static_cast<double>(w0) * inv_area;
      const double l1 = static_cast<double>(w1) * inv_area;
      const double l2 = 1.0 - l0 - l1;
      const double iz = l0 * v0.iz + l1 * v1.iz + l2 * v2.iz;
      if (!(iz > 0)) continue;
      const float z = static_cast<float>(1.0 / iz);
      const size_t o = row + static_cast<size_t>(px - canvas.x0);
      if (!(z < canvas.z[o])) continue;
      canvas.z[o] = z;
      if (fragments) {
        // Perspective-correct weights, then barycentrics of the original (unclipped) face.
        const double p0 = l0 * v0.iz / iz, p1 = l1 * v1.iz / iz, p2 = 1.0 - p0 - p1;
        const Eigen::Vector3d b = p0 * v0.bary + p1 * v1.bary + p2 * v2.bary;
        canvas.instance[o] = instance_index;
        canvas.face[o] = face_index;
        canvas.bary[2 * o] = static_cast<float>(b[1]);
        canvas.bary[2 * o + 1] = static_cast<float>(b[2]);
      }
    }
  }
}

// Draws face `face_index` of a mesh whose camera-frame vertices are `cam_vertices`.
void DrawFace(const Eigen::Matrix3Xd& cam_vertices,
              const Eigen::Matrix3Xi& faces,
              int face_index,
              const geometry::PinholeCamera& camera,
              double near,
              Cull cull,
              int instance_index,
              const Canvas& canvas) {
  ClipVertex in[3];
  bool all_in = true, all_out = true;
  for (int k = 0; k < 3; ++k) {
    in[k].p = cam_vertices.col(faces(k, face_index));
    in[k].bary = Eigen::Vector3d::Unit(k);
    const bool inside = in[k].p.z() >= near;
    all_in = all_in && inside;
    all_out = all_out && !inside;
  }
  if (all_out) return;
  ClipVertex clipped[4];
  int n = 3;
  if (all_in) {
    for (int k = 0; k < 3; ++k) clipped[k] = in[k];
  } else {
    n = ClipNear(in, near, clipped);
    if (n < 3) return;
  }
  ScreenVertex screen[4];
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d& p = clipped[k].p;
    const double iz = 1.0 / p.z();
    const double x = camera.fx * p.x() * iz + camera.cx;
    const double y = camera.fy * p.y() * iz + camera.cy;
    if (!(std::abs(x) < kMaxCoordinate && std::abs(y) < kMaxCoordinate)) return;
    screen[k].x = std::llround(x * kSubpixel);
    screen[k].y = std::llround(y * kSubpixel);
    screen[k].iz = iz;
    screen[k].bary = clipped[k].bary;
  }
  for (int k = 1; k + 1 < n; ++k) {
    RasterTriangle(screen[0], screen[k], screen[k + 1], cull, instance_index, face_index, canvas);
  }
}

Eigen::Matrix3Xd ToCamera(const geometry::Rigid3d& cam_from_obj, const RenderMesh& mesh) {
  return cam_from_obj * Eigen::Matrix3Xd(mesh.vertices.cast<double>());
}

// Bilinear RGB lookup with wrapping, mesh.h's UV convention; values in [0, 255].
Eigen::Vector3f SampleRgb(const cv::Mat& texture, float u, float v) {
  u -= std::floor(u);
  v -= std::floor(v);
  const float x = u * static_cast<float>(texture.cols) - 0.5f;
  const float y = (1.0f - v) * static_cast<float>(texture.rows) - 0.5f;
  const float xf = std::floor(x), yf = std::floor(y);
  const float ax = x - xf, ay = y - yf;
  // u, v in [0, 1) put xf, yf in [−1, n − 1]: one conditional wraps them.
  int x0 = static_cast<int>(xf), y0 = static_cast<int>(yf);
  if (x0 < 0) x0 += texture.cols;
  if (y0 < 0) y0 += texture.rows;
  if (x0 >= texture.cols) x0 -= texture.cols;
  if (y0 >= texture.rows) y0 -= texture.rows;
  const int x1 = x0 + 1 < texture.cols ? x0 + 1 : 0;
  const int y1 = y0 + 1 < texture.rows ? y0 + 1 : 0;
  const cv::Vec3b* r0 = texture.ptr<cv::Vec3b>(y0);
  const cv::Vec3b* r1 = texture.ptr<cv::Vec3b>(y1);
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) {
    const float top = (1 - ax) * r0[x0][c] + ax * r0[x1][c];
    const float bottom = (1 - ax) * r1[x0][c] + ax * r1[x1][c];
    out[c] = (1 - ay) * top + ay * bottom;
  }
  return out;
}

}  // namespace

RenderMesh RenderMesh::FromMesh(const mesh::Mesh& source) {
  source.Check("RenderMesh::FromMesh");
  mesh::Mesh copy;
  const mesh::Mesh* m = &source;
  if (!source.has_normals()) {
    copy = source;
    mesh::ComputeVertexNormals(copy);
    m = &copy;
  }
  RenderMesh out;
  out.vertices = m->vertices.cast<float>();
  out.normals = m->normals.cast<float>();
  out.faces = m->faces;
  if (m->has_uvs()) out.uvs = m->uvs.cast<float>();
  if (m->has_texture()) cv::cvtColor(m->texture, out.texture_rgb, cv::COLOR_BGR2RGB);
  return out;
}

RenderResult Render(const geometry::PinholeCamera& camera,
                    const geometry::Rigid3d& cam_from_world,
                    const std::vector<RenderInstance>& instances,
                    const Light& light,
                    const RenderOptions& options) {
  camera.Check("Render camera");
  SYMFM6D_CHECK(camera.width > 0 && camera.height > 0, "Render: camera size ", camera.width, "×",
                camera.height, " must be positive");
  SYMFM6D_CHECK(options.near_m > 0, "Render: near_m must be positive, got ", options.near_m);
  const int width = camera.width, height = camera.height;
  const size_t n = static_cast<size_t>(width) * height;

  // Scratch buffers reused across calls of a thread (fresh multi-megabyte allocations would cost
  // more in page faults than the rasterization itself).
  thread_local std::vector<float> z, bary;
  thread_local std::vector<int32_t> instance, face;
  z.assign(n, std::numeric_limits<float>::infinity());
  instance.assign(n, -1);
  face.resize(n);
  bary.resize(2 * n);
  const Canvas canvas{0, 0, width, height, z.data(), instance.data(), face.data(), bary.data()};

  std::vector<Eigen::Matrix3Xd> cam_vertices(instances.size());
  for (size_t i = 0; i < instances.size(); ++i) {
    const RenderInstance& inst = instances[i];
    SYMFM6D_CHECK(inst.mesh != nullptr, "Render: instance ", i, " has no mesh");
    const geometry::Rigid3d cam_from_obj = cam_from_world * inst.world_from_obj;
    cam_vertices[i] = ToCamera(cam_from_obj, *inst.mesh);
    const Cull cull = inst.mesh->double_sided ? Cull::kNone : Cull::kBack;
    for (int f = 0; f < inst.mesh->faces.cols(); ++f) {
      DrawFace(cam_vertices[i], inst.mesh->faces, f, camera, options.near_m, cull,
               static_cast<int>(i), canvas);
    }
  }

  RenderResult result;
  result.depth.create(height, width, CV_32FC1);
  result.instance.create(height, width, CV_32SC1);
  for (int v = 0; v < height; ++v) {
    float* d = result.depth.ptr<float>(v);
    int32_t* id = result.instance.ptr<int32_t>(v);
    for (int u = 0; u < width; ++u) {
      const size_t o = static_cast<size_t>(v) * width + u;
      const int i = instance[o];
      d[u] = i >= 0 ? z[o] : 0.0f;
      id[u] = i >= 0 ? instances[i].instance_id : -1;
    }
  }
  if (!options.shade) return result;

  if (!options.background.empty()) {
    SYMFM6D_CHECK(options.background.type() == CV_8UC3 && options.background.cols == width &&
                      options.background.rows == height,
                  "Render: the background must be CV_8UC3 of the image's size ", width, "×",
                  height);
    result.rgb = options.background.clone();
  } else {
    const Eigen::Vector3f& b = options.background_rgb;
    result.rgb =
        cv::Mat(height, width, CV_8UC3,
                cv::Scalar(cv::saturate_cast<uint8_t>(b[0]), cv::saturate_cast<uint8_t>(b[1]),
                           cv::saturate_cast<uint8_t>(b[2])));
  }
  const Eigen::Vector3d light_cam = cam_from_world * light.position_in_world;
  std::vector<Eigen::Matrix3Xf> cam_normals(instances.size()), cam_points(instances.size());
  for (size_t i = 0; i < instances.size(); ++i) {
    cam_points[i] = cam_vertices[i].cast<float>();
    const Eigen::Matrix3f rotation =
        (cam_from_world.rotation() * instances[i].world_from_obj.rotation()).cast<float>();
    cam_normals[i] = rotation * instances[i].mesh->normals;
  }
  const Eigen::Vector3f light_colour = light.colour.cast<float>();
  // Camera frame → the shadow map's light frame.
  Eigen::Matrix3f light_from_cam_r = Eigen::Matrix3f::Identity();
  Eigen::Vector3f light_from_cam_t = Eigen::Vector3f::Zero();
  if (options.shadow != nullptr) {
    SYMFM6D_CHECK(options.shadow->depth.type() == CV_32FC1 && !options.shadow->depth.empty(),
                  "Render: the shadow map has no CV_32FC1 depth");
    const geometry::Rigid3d light_from_cam =
        options.shadow->light_from_world * cam_from_world.Inverse();
    light_from_cam_r = light_from_cam.rotation().cast<float>();
    light_from_cam_t = light_from_cam.translation().cast<float>();
  }
  std::vector<float> specular_cutoff(instances.size(), 2.0f);
  for (size_t i = 0; i < instances.size(); ++i) {
    const float ks = static_cast<float>(light.specular) * instances[i].mesh->specular;
    if (ks > 0) {
      specular_cutoff[i] = std::pow(0.5f / (255.0f * ks), 1.0f / instances[i].mesh->shininess);
    }
  }
  for (int v = 0; v < height; ++v) {
    cv::Vec3b* out = result.rgb.ptr<cv::Vec3b>(v);
    for (int u = 0; u < width; ++u) {
      const size_t o = static_cast<size_t>(v) * width + u;
      const int i = instance[o];
      if (i < 0) continue;
      const RenderMesh& mesh = *instances[i].mesh;
      const int f = face[o];
      const int a = mesh.faces(0, f), b = mesh.faces(1, f), c = mesh.faces(2, f);
      const float b1 = bary[2 * o], b2 = bary[2 * o + 1], b0 = 1.0f - b1 - b2;
      const Eigen::Vector3f p =
          b0 * cam_points[i].col(a) + b1 * cam_points[i].col(b) + b2 * cam_points[i].col(c);
      Eigen::Vector3f normal =
          b0 * cam_normals[i].col(a) + b1 * cam_normals[i].col(b) + b2 * cam_normals[i].col(c);
      const float length = normal.norm();
      normal = length > 0 ? Eigen::Vector3f(normal / length) : Eigen::Vector3f(0, 0, -1);
      const Eigen::Vector3f view = (-p).normalized();
      if (normal.dot(view) < 0) normal = -normal;
      Eigen::Vector3f albedo = mesh.colour * 255.0f;
      if (!mesh.texture_rgb.empty() && mesh.uvs.cols() > 0) {
        const Eigen::Vector2f uv =
            b0 * mesh.uvs.col(a) + b1 * mesh.uvs.col(b) + b2 * mesh.uvs.col(c);
        albedo = SampleRgb(mesh.texture_rgb, uv.x(), uv.y());
      }
      const Eigen::Vector3f to_light = (light_cam.cast<float>() - p).normalized();
      float diffuse = std::max(0.0f, normal.dot(to_light));
      float lit = 1.0f;
      if (options.shadow != nullptr && diffuse > 0) {
        lit = 1.0f - options.shadow->Shadowed(light_from_cam_r * p + light_from_cam_t);
        diffuse *= lit;
      }
      // Specular only where it reaches half a grey level: n·h above (0.5 / (255·ks))^(1/shininess).
      const float ks = static_cast<float>(light.specular) * mesh.specular;
      float specular = 0.0f;
      if (diffuse > 0 && ks > 0) {
        const float n_dot_h = normal.dot((to_light + view).normalized());
        if (n_dot_h > specular_cutoff[i]) specular = lit * std::pow(n_dot_h, mesh.shininess);
      }
      const float shade = static_cast<float>(light.ambient + light.diffuse * diffuse);
      const float highlight = ks * specular * 255.0f;
      for (int k = 0; k < 3; ++k) {
        out[u][k] = cv::saturate_cast<uint8_t>((albedo[k] * shade + highlight) * light_colour[k]);
      }
    }
  }
  return result;
}

float ShadowMap::Shadowed(const Eigen::Vector3f& q) const {
  if (!(q.z() > 0)) return 0.0f;
  const float x = static_cast<float>(camera.fx) * q.x() / q.z() + static_cast<float>(camera.cx);
  const float y = static_cast<float>(camera.fy) * q.y() / q.z() + static_cast<float>(camera.cy);
  if (!(x >= 0 && y >= 0 && x <= depth.cols - 1 && y <= depth.rows - 1)) return 0.0f;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, depth.cols - 1), y1 = std::min(y0 + 1, depth.rows - 1);
  const float limit = q.z() - static_cast<float>(bias_m);
  const float* r0 = depth.ptr<float>(y0);
  const float* r1 = depth.ptr<float>(y1);
  const int hits = (r0[x0] < limit) + (r0[x1] < limit) + (r1[x0] < limit) + (r1[x1] < limit);
  return 0.25f * static_cast<float>(hits);
}

ShadowMap RenderShadowMap(const std::vector<RenderInstance>& occluders,
                          const Light& light,
                          int size,
                          double bias_m) {
  SYMFM6D_CHECK(size >= 2 && size <= 16384, "RenderShadowMap: size must be in [2, 16384], got ",
                size);
  SYMFM6D_CHECK(bias_m >= 0, "RenderShadowMap: bias_m must be >= 0, got ", bias_m);
  ShadowMap map;
  map.bias_m = bias_m;
  map.depth = cv::Mat(size, size, CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  // The occluders' bounding box in the world.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (size_t i = 0; i < occluders.size(); ++i) {
    SYMFM6D_CHECK(occluders[i].mesh != nullptr, "RenderShadowMap: occluder ", i, " has no mesh");
    if (occluders[i].mesh->vertices.cols() == 0) continue;
    const Eigen::Matrix3Xd world =
        occluders[i].world_from_obj * Eigen::Matrix3Xd(occluders[i].mesh->vertices.cast<double>());
    lo = lo.cwiseMin(world.rowwise().minCoeff());
    hi = hi.cwiseMax(world.rowwise().maxCoeff());
  }
  const Eigen::Vector3d& eye = light.position_in_world;
  Eigen::Vector3d forward = lo.x() <= hi.x() ? Eigen::Vector3d(0.5 * (lo + hi) - eye)
                                             : Eigen::Vector3d(-Eigen::Vector3d::UnitZ());
  if (forward.norm() < 1e-9) forward = -Eigen::Vector3d::UnitZ();
  forward.normalize();
  const Eigen::Vector3d up =
      std::abs(forward.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x_axis = up.cross(forward).normalized();
  const Eigen::Vector3d y_axis = forward.cross(x_axis);
  Eigen::Matrix3d light_from_world;
  light_from_world.row(0) = x_axis.transpose();
  light_from_world.row(1) = y_axis.transpose();
  light_from_world.row(2) = forward.transpose();
  map.light_from_world = geometry::Rigid3d::Unchecked(light_from_world, -light_from_world * eye);
  // The widest tangent of the box's corners; corners behind (or at) the light: the cap.
  constexpr double kMaxTan = 4.0;
  double widest = 1e-3;
  if (lo.x() <= hi.x()) {
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                              (corner & 4) ? hi.z() : lo.z());
      const Eigen::Vector3d q = map.light_from_world * p;
      if (q.z() <= 1e-3) {
        widest = kMaxTan;
        break;
      }
      widest = std::max({widest, std::abs(q.x() / q.z()), std::abs(q.y() / q.z())});
    }
  }
  widest = std::min(widest * 1.02, kMaxTan);
  const double half = 0.5 * (size - 1);
  map.camera = geometry::PinholeCamera{half / widest, half / widest, half, half, size, size};
  const Canvas canvas{0, 0, size, size, map.depth.ptr<float>(0)};
  for (const RenderInstance& occluder : occluders) {
    const Eigen::Matrix3Xd cam_vertices =
        ToCamera(map.light_from_world * occluder.world_from_obj, *occluder.mesh);
    for (int f = 0; f < occluder.mesh->faces.cols(); ++f) {
      DrawFace(cam_vertices, occluder.mesh->faces, f, map.camera, 1e-3,
               occluder.mesh->double_sided ? Cull::kNone : Cull::kFront, -1, canvas);
    }
  }
  return map;
}

Silhouette RenderSilhouette(const geometry::PinholeCamera& camera,
                            const geometry::Rigid3d& cam_from_obj,
                            const RenderMesh& mesh,
                            int max_margin,
                            double near_m) {
  SYMFM6D_CHECK(max_margin >= 0, "RenderSilhouette: max_margin must be >= 0, got ", max_margin);
  SYMFM6D_CHECK(near_m > 0, "RenderSilhouette: near_m must be positive, got ", near_m);
  const Eigen::Matrix3Xd cam_vertices = ToCamera(cam_from_obj, mesh);
  // The projection's extent: vertices in front of the near plane, plus (when the mesh crosses
  // it) the whole allowed canvas, since clipped edges can project anywhere.
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  bool crosses = false;
  int in_front = 0;
  for (int k = 0; k < cam_vertices.cols(); ++k) {
    const Eigen::Vector3d p = cam_vertices.col(k);
    if (p.z() < near_m) {
      crosses = true;
      continue;
    }
    ++in_front;
    const double x = camera.fx * p.x() / p.z() + camera.cx;
    const double y = camera.fy * p.y() / p.z() + camera.cy;
    xmin = std::min(xmin, x), xmax = std::max(xmax, x);
    ymin = std::min(ymin, y), ymax = std::max(ymax, y);
  }
  Silhouette out;
  if (in_front == 0) return out;
  const int lo_x = -max_margin, hi_x = camera.width + max_margin;  // [lo, hi)
  const int lo_y = -max_margin, hi_y = camera.height + max_margin;
  int x0 = lo_x, x1 = hi_x, y0 = lo_y, y1 = hi_y;
  if (!crosses) {
    if (!(xmin <= xmax)) return out;
    x0 = std::max(lo_x, static_cast<int>(std::floor(std::max(xmin, -1e9))));
    x1 = std::min(hi_x, static_cast<int>(std::ceil(std::min(xmax, 1e9))) + 1);
    y0 = std::max(lo_y, static_cast<int>(std::floor(std::max(ymin, -1e9))));
    y1 = std::min(hi_y, static_cast<int>(std::ceil(std::min(ymax, 1e9))) + 1);
  }
  if (x0 >= x1 || y0 >= y1) return out;
  const int w = x1 - x0, h = y1 - y0;
  thread_local std::vector<float> z;
  z.assign(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
  const Canvas canvas{x0, y0, w, h, z.data()};
  for (int f = 0; f < mesh.faces.cols(); ++f) {
    DrawFace(cam_vertices, mesh.faces, f, camera, near_m,
             mesh.double_sided ? Cull::kNone : Cull::kBack, -1, canvas);
  }
  out.rect = cv::Rect(x0, y0, w, h);
  out.depth.create(h, w, CV_32FC1);
  int bx0 = std::numeric_limits<int>::max(), by0 = bx0, bx1 = std::numeric_limits<int>::min(),
      by1 = bx1;
  for (int v = 0; v < h; ++v) {
    float* d = out.depth.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const float value = z[static_cast<size_t>(v) * w + u];
      if (std::isfinite(value)) {
        d[u] = value;
        ++out.pixel_count;
        bx0 = std::min(bx0, u), bx1 = std::max(bx1, u);
        by0 = std::min(by0, v), by1 = std::max(by1, v);
      } else {
        d[u] = 0.0f;
      }
    }
  }
  if (out.pixel_count > 0) out.bbox = Eigen::Vector4i(x0 + bx0, y0 + by0, bx1 - bx0, by1 - by0);
  return out;
}

RenderMesh MakeTexturedQuad(double size_x,
                            double size_y,
                            const cv::Mat& texture_bgr,
                            double tile_m) {
  SYMFM6D_CHECK(size_x > 0 && size_y > 0, "MakeTexturedQuad: size must be positive, got ", size_x,
                "×", size_y);
  SYMFM6D_CHECK(tile_m > 0, "MakeTexturedQuad: tile_m must be positive, got ", tile_m);
  RenderMesh quad;
  const float hx = static_cast<float>(size_x / 2), hy = static_cast<float>(size_y / 2);
  quad.vertices.resize(3, 4);
  quad.vertices << -hx, hx, hx, -hx, -hy, -hy, hy, hy, 0, 0, 0, 0;
  quad.normals = Eigen::Matrix3Xf::Zero(3, 4);
  quad.normals.row(2).setOnes();
  quad.faces.resize(3, 2);
  quad.faces << 0, 0, 1, 2, 2, 3;
  quad.uvs.resize(2, 4);
  const float tu = static_cast<float>(size_x / tile_m), tv = static_cast<float>(size_y / tile_m);
  quad.uvs << 0, tu, tu, 0, 0, 0, tv, tv;
  if (!texture_bgr.empty()) {
    SYMFM6D_CHECK(texture_bgr.type() == CV_8UC3, "MakeTexturedQuad: texture must be CV_8UC3");
    cv::cvtColor(texture_bgr, quad.texture_rgb, cv::COLOR_BGR2RGB);
  }
  quad.double_sided = true;
  quad.specular = 0.1f;
  return quad;
}

}  // namespace symfm6d::render
