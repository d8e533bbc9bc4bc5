// One synthetic multi-view scene in memory: objects placed on a textured table, a random light,
// a camera rig, and per view the rendered RGB, depth and instance images with every BOP
// ground-truth quantity (poses, full and visible masks, pixel counts, boxes).
//
// Ground truth follows bop_toolkit's calc_gt_info.py (formats_metrics.md §1):
//  - mask/      the object's full silhouette rendered alone, cut to the image;
//  - px_count_all and bbox_obj from the silhouette on a canvas extending `silhouette_margin`
//    pixels past every border (BOP: the image size), so truncated parts count;
//  - px_count_valid: silhouette pixels (in the image) with depth > 0;
//  - mask_visib/ and px_count_visib: the "bop19" rule on distance images,
//    (d_model − d_test <= visib_delta_m OR d_test == 0) AND d_model > 0, d_test from the depth
//    image that is written (after noise);
//  - visib_fract = px_count_visib / px_count_all (0 when px_count_all is 0); boxes are
//    [x, y, xmax − xmin, ymax − ymin], [−1 −1 −1 −1] when empty.
// Every object of the scene is annotated in every view, even when it is out of sight.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/render/rasterizer.h"
#include "symfm6d/render/rig.h"
#include "symfm6d/render/scene.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::render {

/// Kinect-like depth noise (off by default): Gaussian with σ = sigma_per_m2 · z², and dropouts
/// (depth 0) with probability `edge_dropout` where the depth jumps by more than `edge_jump_m`
/// to a 4-neighbour.
struct DepthNoiseOptions {
  bool enabled = false;
  double sigma_per_m2 = 0.0015;  ///< σ = 1.5 mm · (z / 1 m)².
  double edge_jump_m = 0.02;
  double edge_dropout = 0.5;
  void Check() const;
};

struct SceneOptions {
  int width = 640;   ///< Key `width`, pixels.
  int height = 480;  ///< Key `height`.
  /// Intrinsics in pixels (keys `fx`, `fy`, `cx`, `cy`); 0 (the default): YCB-Video's K1 scaled
  /// to width × height. Set all four or none.
  double fx = 0, fy = 0, cx = 0, cy = 0;
  /// The intrinsics: fx, fy, cx, cy when set, else YCB-Video's K1 scaled to width × height.
  geometry::PinholeCamera Camera() const;
  TableOptions table;
  PlacementOptions placement;
  RigOptions rig;
  /// Rig poses per placement: views per scene = view_sets × rig cameras (each set drawn anew;
  /// FixCam repeats its poses).
  int view_sets = 1;
  double visib_delta_m = 0.005;  ///< BOP's delta for synthetic (PBR) data: 5 mm.
  int silhouette_margin = -1;    ///< Pixels past each border; −1: max(width, height).
  DepthNoiseOptions noise;
  ObjectSetOptions objects;
  // Lighting, drawn per scene.
  double light_min_height_m = 0.8;
  double light_max_height_m = 1.8;
  double light_radius_m = 0.8;  ///< Light xy drawn within this radius of the table centre.
  /// Key `light.shadows`: objects cast shadows (a shadow map from the light, one per scene) on
  /// the table and on each other; ambient light stays.
  bool shadows = true;
  int shadow_map_size = 512;     ///< Key `light.shadow_map_size`: texels per side.
  double shadow_bias_m = 0.003;  ///< Key `light.shadow_bias_m`: depth tolerance, metres.
  /// Throws core::Error naming the key of a value out of range.
  void Check() const;
};

/// Reads scene options from a YAML file (configs/generate/default.yaml documents every key):
/// top-level width, height, view_sets, visib_delta_m, silhouette_margin and the sections table,
/// placement, rig (with `type`: fixcam, wigglecam, symmovcam), noise, light and objects, each key
/// named as the option it sets. Keys that are absent keep their value in `options`. Throws
/// core::Error naming the file and the key on an unknown key, a value of the wrong type or a bad
/// value.
void LoadSceneConfig(const std::string& path, SceneOptions& options);
/// The same from YAML text; `what` names the source in errors.
void ParseSceneConfig(const std::string& yaml_text, const std::string& what, SceneOptions& options);

/// Textures shared by all scenes (procedural, deterministic): table tops and backgrounds.
struct SceneAssets {
  std::vector<RenderMesh> tables;    ///< Textured quads of the table size.
  std::vector<cv::Mat> backgrounds;  ///< CV_8UC3 RGB of the image size.
};
SceneAssets MakeSceneAssets(const SceneOptions& options, uint64_t seed = 0);

/// One object's annotation in one view.
struct ObjectView {
  int obj_id = 0;
  geometry::Rigid3d cam_from_obj;
  io::BopGtInfo info;
  cv::Mat mask;        ///< CV_8UC1 0/255, image size: full silhouette.
  cv::Mat mask_visib;  ///< CV_8UC1 0/255: visible part (bop19 rule).
};

struct SceneView {
  geometry::PinholeCamera camera;
  geometry::Rigid3d cam_from_world;            ///< True pose.
  geometry::Rigid3d annotated_cam_from_world;  ///< Annotated (differs for WiggleCam).
  cv::Mat rgb;                                 ///< CV_8UC3 RGB.
  cv::Mat depth;     ///< CV_32FC1 metres (noisy when noise is on), 0 = none.
  cv::Mat instance;  ///< CV_32SC1 index into `objects` (gt id), −1 = table/background.
  std::vector<ObjectView> objects;  ///< Same order as SyntheticScene::objects.
};

/// Where GenerateScene spent its time (wall clock, seconds).
struct SceneTiming {
  double placement_s = 0;  ///< PlaceObjects (the physics simulation, retries included).
  double render_s = 0;     ///< The shadow map and the views' RGB-D renders.
  double annotate_s = 0;   ///< Silhouettes, masks and pixel counts of every object in every view.
};

struct SyntheticScene {
  std::vector<PlacedObject> objects;
  Light light;
  std::vector<SceneView> views;
  SceneTiming timing;
};

/// Generates one scene. Deterministic for a given seed (use core::DeriveSeed(seed, scene_index)).
SyntheticScene GenerateScene(const std::vector<CatalogueObject>& catalogue,
                             const SceneAssets& assets,
                             const SceneOptions& options,
                             uint64_t seed);

/// Applies DepthNoiseOptions to a CV_32FC1 depth image in place. Deterministic for a seed.
void ApplyDepthNoise(cv::Mat& depth, const DepthNoiseOptions& options, uint64_t seed);

/// A preview sheet (CV_8UC3 RGB): one row per view with the RGB image, the depth coloured
/// (turbo-like colour map, black = none) and the instance labels in distinct colours.
cv::Mat MakePreviewSheet(const SyntheticScene& scene, int max_views = 4);

}  // namespace symfm6d::render
