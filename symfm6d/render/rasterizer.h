// A CPU z-buffer rasterizer for synthetic RGB-D frames: triangles of posed meshes into one
// PinholeCamera image, with float depth, instance ids and shaded, textured RGB.
//
// Conventions.
//  - Frames: meshes are in their object frame (metres); each instance has world_from_obj; the view
//    is given by cam_from_world (OpenCV axes: x right, y down, z forward).
//  - Pixels: pixel (u, v) is sampled at the image point (u, v), the convention of
//    geometry::PinholeCamera::BackProject (no +0.5 shift), so a rendered depth z at (u, v)
//    back-projects exactly onto the surface.
//  - Coverage: a pixel belongs to a triangle when it lies inside it or on a top-left edge (the
//    D3D/OpenGL fill rule), so triangles that share an edge never cover a pixel twice or leave a
//    crack.
//  - Depth is camera z in metres (BOP's depth, not the distance along the ray); 0 = nothing.
//  - Interpolation of UVs, normals and positions is perspective-correct (barycentrics weighted by
//    1/z).
//  - Near plane: triangles crossing z = near are clipped (Sutherland–Hodgman against that one
//    plane, then fanned), triangles entirely in front of it are dropped. Nothing is clipped
//    against the image border: pixels are simply restricted to the target rectangle.
//  - Shading: albedo (texture through the mesh's UVs, bilinear, or a constant colour) times
//    (ambient + diffuse·max(0, n·l)) plus Blinn–Phong specular, with one point light; normals are
//    interpolated vertex normals turned towards the viewer.
//  - Shadows (optional, RenderOptions::shadow): a shadow map of the light holds the depth of the
//    occluders' back faces seen from the light (front faces culled, so lit surfaces do not shadow
//    themselves); a shaded point further from the light than the map (by more than the bias) loses
//    its diffuse and specular light, ambient stays. The four nearest texels are tested and
//    averaged (percentage-closer filtering), which softens the shadow edge by a texel.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/mesh/mesh.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <vector>

namespace symfm6d::render {

/// A mesh prepared for rasterization (float copies, an RGB texture). Immutable once built and
/// safe to share between threads.
struct RenderMesh {
  Eigen::Matrix3Xf vertices;  ///< 3×N, metres, object frame.
  Eigen::Matrix3Xf normals;   ///< 3×N unit vertex normals, object frame.
  Eigen::Matrix2Xf uvs;       ///< 2×N texture coordinates (mesh.h convention), or empty.
  Eigen::Matrix3Xi faces;     ///< 3×F, counter-clockwise seen from outside.
  cv::Mat texture_rgb;        ///< CV_8UC3 in RGB order, or empty.
  Eigen::Vector3f colour =
      Eigen::Vector3f(0.7f, 0.7f, 0.7f);  ///< RGB albedo in [0, 1] (untextured).
  float specular = 0.25f;                 ///< Specular weight (0 = matte).
  float shininess = 24.0f;                ///< Blinn–Phong exponent.
  /// Drawn from both sides (open surfaces such as the table); closed meshes are back-face culled.
  bool double_sided = false;

  /// From a mesh.h Mesh (checked): vertex normals are computed when missing, the BGR texture is
  /// converted to RGB.
  static RenderMesh FromMesh(const mesh::Mesh& mesh);
};

/// A posed mesh in the scene.
struct RenderInstance {
  const RenderMesh* mesh = nullptr;
  geometry::Rigid3d world_from_obj;
  /// Written to RenderResult::instance; −1 marks scenery (table) that is not an object.
  int instance_id = -1;
};

/// One point light.
struct Light {
  Eigen::Vector3d position_in_world = Eigen::Vector3d(0.3, -0.2, 1.5);  ///< Metres.
  Eigen::Vector3d colour = Eigen::Vector3d::Ones();                     ///< RGB multipliers.
  double ambient = 0.35;
  double diffuse = 0.75;
  double specular = 1.0;  ///< Scales each mesh's own specular weight.
};

/// The shadow map of a point light: a square pinhole image at the light, aimed at the occluders.
struct ShadowMap {
  geometry::PinholeCamera camera;      ///< The light's camera (pixels of `depth`).
  geometry::Rigid3d light_from_world;  ///< Its pose (OpenCV axes, z towards the occluders).
  /// CV_32FC1 camera z (metres, light frame) of the nearest back face, +inf where none.
  cv::Mat depth;
  double bias_m = 0.003;  ///< A point counts as shadowed when further than depth + bias.
  /// The shadowed fraction in [0, 1] of a point given in the light's frame (0 outside the map).
  float Shadowed(const Eigen::Vector3f& point_in_light) const;
};

/// Renders the shadow map of `light` for `occluders` (their back faces), `size` × `size` texels,
/// aimed at the occluders' bounding box and just covering it (the frustum is capped at ±76° off
/// its axis: points outside it are lit). Throws core::Error on a bad size or a null mesh.
ShadowMap RenderShadowMap(const std::vector<RenderInstance>& occluders,
                          const Light& light,
                          int size = 1024,
                          double bias_m = 0.003);

struct RenderOptions {
  double near_m = 0.01;  ///< Near plane, metres (> 0).
  /// Background RGB (CV_8UC3, RGB order) of the image's size shown where nothing is hit; empty:
  /// `background_rgb`.
  cv::Mat background;
  Eigen::Vector3f background_rgb = Eigen::Vector3f(40, 40, 48);  ///< [0, 255].
  bool shade = true;  ///< False: depth and instances only (rgb stays empty).
  /// Shadows from this map (made for the same light; not owned), or none when null.
  const ShadowMap* shadow = nullptr;
};

struct RenderResult {
  cv::Mat depth;     ///< CV_32FC1 camera z in metres, 0 where nothing is hit.
  cv::Mat instance;  ///< CV_32SC1 RenderInstance::instance_id, −1 for background and scenery.
  cv::Mat rgb;       ///< CV_8UC3 in RGB order (empty when options.shade is false).
};

/// Renders `instances` seen by `camera` at cam_from_world under `light`. Throws core::Error on a
/// bad camera, a null mesh or a background of the wrong size or type.
RenderResult Render(const geometry::PinholeCamera& camera,
                    const geometry::Rigid3d& cam_from_world,
                    const std::vector<RenderInstance>& instances,
                    const Light& light,
                    const RenderOptions& options = {});

/// The full silhouette of one mesh rendered alone (BOP's "render each object alone"), on the pixel
/// rectangle that covers its whole projection, not cut at the image border: the source of BOP's
/// px_count_all, bbox_obj and mask/.
struct Silhouette {
  /// Pixel rectangle of `depth` in image coordinates (may extend past the image, and is limited
  /// to `max_margin` pixels around it). Empty when nothing projects in front of the camera.
  cv::Rect rect;
  cv::Mat depth;        ///< CV_32FC1 over `rect`, camera z in metres, 0 = not covered.
  int pixel_count = 0;  ///< Covered pixels in `rect` (px_count_all).
  /// Tight [x, y, w, h] of the covered pixels in image coordinates, w = xmax − xmin (BOP's
  /// misc.calc_2d_bbox); (−1, −1, −1, −1) when nothing is covered.
  Eigen::Vector4i bbox = Eigen::Vector4i::Constant(-1);
};

/// Renders `mesh` at `cam_from_obj` alone. The canvas extends up to `max_margin` pixels beyond
/// each image border (BOP renders on a canvas 3× the image, i.e. margin = image size).
Silhouette RenderSilhouette(const geometry::PinholeCamera& camera,
                            const geometry::Rigid3d& cam_from_obj,
                            const RenderMesh& mesh,
                            int max_margin,
                            double near_m = 0.01);

/// A textured rectangle in the z = 0 plane of its own frame, centred at the origin, normal +z,
/// size_x × size_y metres, UVs repeating the texture every `tile_m` metres; double-sided.
RenderMesh MakeTexturedQuad(double size_x,
                            double size_y,
                            const cv::Mat& texture_bgr,
                            double tile_m);

}  // namespace symfm6d::render
