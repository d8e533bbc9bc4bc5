#include "symfm6d/render/generator.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"
#include "symfm6d/core/text.h"
#include "symfm6d/core/timer.h"

#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>

namespace symfm6d::render {
namespace {

// Noise in [0, 1] on a coarse grid, smoothly upsampled to width × height (CV_32FC1).
cv::Mat SmoothNoise(int width, int height, int cells, cv::RNG& rng) {
  cv::Mat coarse(std::max(2, cells * height / std::max(width, 1)), std::max(2, cells), CV_32FC1);
  rng.fill(coarse, cv::RNG::UNIFORM, 0.0f, 1.0f);
  cv::Mat fine;
  cv::resize(coarse, fine, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
  return fine;
}

cv::Vec3f RandomColour(cv::RNG& rng, float lo, float hi) {
  return cv::Vec3f(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
}

// A table texture (BGR): 0 wood-like stripes, 1 tiles, 2 mottled stone.
cv::Mat TableTexture(int kind, int size, cv::RNG& rng) {
  cv::Mat texture(size, size, CV_8UC3);
  const cv::Mat noise = SmoothNoise(size, size, 16, rng);
  const cv::Mat fine = SmoothNoise(size, size, 96, rng);
  const cv::Vec3f a = RandomColour(rng, 60, 200), b = RandomColour(rng, 30, 160);
  const float stripes = static_cast<float>(rng.uniform(6, 14));
  for (int y = 0; y < size; ++y) {
    cv::Vec3b* row = texture.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size; ++x) {
      float t = 0;
      const float n = noise.at<float>(y, x), f = fine.at<float>(y, x);
      if (kind == 0) {
        t = 0.5f + 0.5f * std::sin(2.0f * static_cast<float>(M_PI) *
                                   (stripes * static_cast<float>(x) / size + 1.5f * n));
      } else if (kind == 1) {
        const int cell = size / 4;
        const bool odd = ((x / cell) + (y / cell)) % 2 == 1;
        const bool grout = (x % cell) < 3 || (y % cell) < 3;
        t = grout ? 0.1f : (odd ? 0.8f : 0.35f);
      } else {
        t = n;
      }
      const float mix = std::clamp(0.8f * t + 0.2f * f, 0.0f, 1.0f);
      for (int c = 0; c < 3; ++c) {
        row[x][c] = cv::saturate_cast<uint8_t>(mix * a[c] + (1 - mix) * b[c]);
      }
    }
  }
  return texture;
}

// A background (RGB): a vertical gradient with soft blotches.
cv::Mat Background(int width, int height, cv::RNG& rng) {
  cv::Mat image(height, width, CV_8UC3);
  const cv::Mat noise = SmoothNoise(width, height, 8, rng);
  const cv::Vec3f top = RandomColour(rng, 80, 230), bottom = RandomColour(rng, 20, 120);
  for (int y = 0; y < height; ++y) {
    cv::Vec3b* row = image.ptr<cv::Vec3b>(y);
    const float t = static_cast<float>(y) / std::max(1, height - 1);
    for (int x = 0; x < width; ++x) {
      const float n = 0.75f + 0.5f * noise.at<float>(y, x);
      for (int c = 0; c < 3; ++c) {
        row[x][c] = cv::saturate_cast<uint8_t>(n * ((1 - t) * top[c] + t * bottom[c]));
      }
    }
  }
  return image;
}

cv::Vec3b LabelColour(int id) {
  if (id < 0) return cv::Vec3b(0, 0, 0);
  // Golden-angle hues, full saturation (HSV → RGB).
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((id * 47) % 180, 200 + (id * 13) % 56, 255)), rgb;
  cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB);
  return rgb.at<cv::Vec3b>(0, 0);
}

// Fills the BOP ground truth of one object in one view.
ObjectView AnnotateObject(const geometry::PinholeCamera& camera,
                          const geometry::Rigid3d& cam_from_obj,
                          const RenderMesh& mesh,
                          const cv::Mat& depth,
                          const SceneOptions& options,
                          int obj_id) {
  const int margin = options.silhouette_margin >= 0 ? options.silhouette_margin
                                                    : std::max(camera.width, camera.height);
  const Silhouette silhouette = RenderSilhouette(camera, cam_from_obj, mesh, margin);
  ObjectView view;
  view.obj_id = obj_id;
  view.cam_from_obj = cam_from_obj;
  view.mask = cv::Mat::zeros(camera.height, camera.width, CV_8UC1);
  view.mask_visib = cv::Mat::zeros(camera.height, camera.width, CV_8UC1);
  view.info.px_count_all = silhouette.pixel_count;
  const cv::Rect inside = silhouette.rect & cv::Rect(0, 0, camera.width, camera.height);
  int xmin = camera.width, ymin = camera.height, xmax = -1, ymax = -1;
  for (int y = inside.y; y < inside.y + inside.height; ++y) {
    const float* model = silhouette.depth.ptr<float>(y - silhouette.rect.y);
    const float* test = depth.ptr<float>(y);
    uint8_t* mask = view.mask.ptr<uint8_t>(y);
    uint8_t* visib = view.mask_visib.ptr<uint8_t>(y);
    const double ry = (y - camera.cy) / camera.fy;
    for (int x = inside.x; x < inside.x + inside.width; ++x) {
      const float z_model = model[x - silhouette.rect.x];
      if (!(z_model > 0)) continue;
      mask[x] = 255;
      const float z_test = test[x];
      if (z_test > 0) ++view.info.px_count_valid;
      const double rx = (x - camera.cx) / camera.fx;
      const double to_distance = std::sqrt(rx * rx + ry * ry + 1.0);
      const double d_model = z_model * to_distance, d_test = z_test * to_distance;
      if (d_model - d_test <= options.visib_delta_m || z_test == 0) {
        visib[x] = 255;
        ++view.info.px_count_visib;
        xmin = std::min(xmin, x), xmax = std::max(xmax, x);
        ymin = std::min(ymin, y), ymax = std::max(ymax, y);
      }
    }
  }
  if (view.info.px_count_visib > 0) {
    view.info.bbox_obj = silhouette.bbox;
    view.info.bbox_visib = Eigen::Vector4i(xmin, ymin, xmax - xmin, ymax - ymin);
  }
  view.info.visib_fract =
      view.info.px_count_all > 0
          ? static_cast<double>(view.info.px_count_visib) / view.info.px_count_all
          : 0.0;
  return view;
}

// Applies the entries of a YAML map through `setters` (key → setter); `prefix` names the section.
using Setter = std::function<void(const YAML::Node&)>;
void ApplyMap(const YAML::Node& node,
              const std::string& what,
              const std::string& prefix,
              const std::map<std::string, Setter>& setters) {
  SYMFM6D_CHECK(node.IsMap(), what, ": '", prefix.empty() ? "(top level)" : prefix,
                "' must be a map of keys");
  for (const auto& entry : node) {
    SYMFM6D_CHECK(entry.first.IsScalar(), what, ": '", prefix.empty() ? "(top level)" : prefix,
                  "' has a key that is not a name (a list or map as a key)");
    const std::string key = entry.first.as<std::string>();
    const std::string full = prefix.empty() ? key : prefix + "." + key;
    const auto it = setters.find(key);
    if (it == setters.end()) {
      std::vector<std::string> valid;
      for (const auto& [name, setter] : setters) valid.push_back(name);
      SYMFM6D_THROW(what, ": unknown key '", full, "' (did you mean '",
                    prefix.empty() ? "" : prefix + ".", core::NearestKey(key, valid), "'?)");
    }
    try {
      it->second(entry.second);
    } catch (const YAML::Exception& e) {
      SYMFM6D_THROW(what, ": key '", full, "' has a value of the wrong type (", e.what(), ")");
    } catch (const core::Error& e) {
      const std::string message = e.what();
      if (message.rfind(what, 0) == 0) throw;  // Already names the file and key (a section).
      SYMFM6D_THROW(what, ": key '", full, "': ", message);
    }
  }
}

template <typename T>
Setter Set(T& target) {
  return [&target](const YAML::Node& value) { target = value.as<T>(); };
}

}  // namespace

void ParseSceneConfig(const std::string& yaml_text,
                      const std::string& what,
                      SceneOptions& options) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    SYMFM6D_THROW(what, ": not valid YAML: ", e.what());
  }
  if (root.IsNull()) return;
  TableOptions& table = options.table;
  PlacementOptions& placement = options.placement;
  RigOptions& rig = options.rig;
  DepthNoiseOptions& noise = options.noise;
  const std::map<std::string, Setter> table_keys = {{"size_x", Set(table.size_x)},
                                                    {"size_y", Set(table.size_y)},
                                                    {"thickness", Set(table.thickness)},
                                                    {"texture_tile_m", Set(table.texture_tile_m)}};
  PhysicsOptions& physics = placement.physics;
  const std::map<std::string, Setter> physics_keys = {
      {"rate_hz", Set(physics.rate_hz)},
      {"walls_s", Set(physics.walls_s)},
      {"release_s", Set(physics.release_s)},
      {"settle_linear_mps", Set(physics.settle_linear_mps)},
      {"settle_angular_rps", Set(physics.settle_angular_rps)},
      {"friction", Set(physics.friction)},
      {"rolling_friction", Set(physics.rolling_friction)},
      {"restitution", Set(physics.restitution)},
      {"linear_damping", Set(physics.linear_damping)},
      {"angular_damping", Set(physics.angular_damping)},
      {"drop_gap_m", Set(physics.drop_gap_m)},
      {"hull_margin_m", Set(physics.hull_margin_m)}};
  auto section = [&](const std::string& name, const std::map<std::string, Setter>& keys) {
    return [&what, name, &keys](const YAML::Node& value) { ApplyMap(value, what, name, keys); };
  };
  const std::map<std::string, Setter> placement_keys = {
      {"method",
       [&placement](const YAML::Node& value) {
         placement.method = ParsePlacementMethod(value.as<std::string>(), "method");
       }},
      {"physics", section("placement.physics", physics_keys)},
      {"objects_min", Set(placement.objects_min)},
      {"objects_max", Set(placement.objects_max)},
      {"area_x", Set(placement.area_x)},
      {"area_y", Set(placement.area_y)},
      {"gap_m", Set(placement.gap_m)},
      {"upright_probability", Set(placement.upright_probability)},
      {"distinct", Set(placement.distinct)},
      {"attempts_per_object", Set(placement.attempts_per_object)},
      {"scene_attempts", Set(placement.scene_attempts)}};
  const std::map<std::string, Setter> rig_keys = {
      {"type",
       [&rig](const YAML::Node& value) {
         rig.type = ParseRigType(value.as<std::string>(), "type");
       }},
      {"distance_m", Set(rig.distance_m)},
      {"elevation_deg", Set(rig.elevation_deg)},
      {"azimuth0_deg", Set(rig.azimuth0_deg)},
      {"wiggle_position_m", Set(rig.wiggle_position_m)},
      {"wiggle_rotation_deg", Set(rig.wiggle_rotation_deg)},
      {"min_distance_m", Set(rig.min_distance_m)},
      {"max_distance_m", Set(rig.max_distance_m)},
      {"min_elevation_deg", Set(rig.min_elevation_deg)},
      {"max_elevation_deg", Set(rig.max_elevation_deg)},
      {"target_jitter_m", Set(rig.target_jitter_m)},
      {"min_height_m", Set(rig.min_height_m)}};
  const std::map<std::string, Setter> noise_keys = {{"enabled", Set(noise.enabled)},
                                                    {"sigma_per_m2", Set(noise.sigma_per_m2)},
                                                    {"edge_jump_m", Set(noise.edge_jump_m)},
                                                    {"edge_dropout", Set(noise.edge_dropout)}};
  const std::map<std::string, Setter> light_keys = {
      {"min_height_m", Set(options.light_min_height_m)},
      {"max_height_m", Set(options.light_max_height_m)},
      {"radius_m", Set(options.light_radius_m)},
      {"shadows", Set(options.shadows)},
      {"shadow_map_size", Set(options.shadow_map_size)},
      {"shadow_bias_m", Set(options.shadow_bias_m)}};
  ObjectSetOptions& objects = options.objects;
  const std::map<std::string, Setter> object_keys = {{"extras", Set(objects.extras)},
                                                     {"ids", Set(objects.ids)},
                                                     {"scans", Set(objects.scans)},
                                                     {"scan_size_cm", Set(objects.scan_size_cm)}};
  const std::map<std::string, Setter> top = {{"width", Set(options.width)},
                                             {"height", Set(options.height)},
                                             {"fx", Set(options.fx)},
                                             {"fy", Set(options.fy)},
                                             {"cx", Set(options.cx)},
                                             {"cy", Set(options.cy)},
                                             {"view_sets", Set(options.view_sets)},
                                             {"visib_delta_m", Set(options.visib_delta_m)},
                                             {"silhouette_margin", Set(options.silhouette_margin)},
                                             {"table", section("table", table_keys)},
                                             {"placement", section("placement", placement_keys)},
                                             {"rig", section("rig", rig_keys)},
                                             {"noise", section("noise", noise_keys)},
                                             {"light", section("light", light_keys)},
                                             {"objects", section("objects", object_keys)}};
  ApplyMap(root, what, "", top);
  try {
    options.Check();
  } catch (const core::Error& e) {
    SYMFM6D_THROW(what, ": ", e.what());
  }
}

void LoadSceneConfig(const std::string& path, SceneOptions& options) {
  std::ifstream stream(path);
  SYMFM6D_CHECK(stream.good(), "config file '", path, "' cannot be opened");
  std::stringstream text;
  text << stream.rdbuf();
  ParseSceneConfig(text.str(), "config file '" + path + "'", options);
}

void DepthNoiseOptions::Check() const {
  SYMFM6D_CHECK(sigma_per_m2 >= 0, "noise sigma_per_m2 must be >= 0, got ", sigma_per_m2);
  SYMFM6D_CHECK(edge_jump_m > 0, "noise edge_jump_m must be positive, got ", edge_jump_m);
  SYMFM6D_CHECK(edge_dropout >= 0 && edge_dropout <= 1, "noise edge_dropout must be in [0, 1]");
}

geometry::PinholeCamera SceneOptions::Camera() const {
  if (fx > 0) return geometry::PinholeCamera{fx, fy, cx, cy, width, height};
  geometry::PinholeCamera k1 = geometry::YcbCameraK1();
  geometry::PinholeCamera camera;
  const double sx = static_cast<double>(width) / k1.width;
  const double sy = static_cast<double>(height) / k1.height;
  camera.fx = k1.fx * sx;
  camera.fy = k1.fy * sy;
  camera.cx = k1.cx * sx;
  camera.cy = k1.cy * sy;
  camera.width = width;
  camera.height = height;
  return camera;
}

void SceneOptions::Check() const {
  SYMFM6D_CHECK(width >= 8 && width <= 8192, "width must be in [8, 8192], got ", width);
  SYMFM6D_CHECK(height >= 8 && height <= 8192, "height must be in [8, 8192], got ", height);
  const bool any_intrinsic = fx != 0 || fy != 0 || cx != 0 || cy != 0;
  SYMFM6D_CHECK(!any_intrinsic || (fx > 0 && fy > 0 && std::isfinite(fx) && std::isfinite(fy) &&
                                   std::isfinite(cx) && std::isfinite(cy)),
                "fx, fy, cx, cy must all be set (fx, fy > 0) or all be 0 (YCB-Video's K1 "
                "scaled), got ",
                fx, ", ", fy, ", ", cx, ", ", cy);
  table.Check();
  placement.Check(table);
  rig.Check();
  noise.Check();
  objects.Check();
  SYMFM6D_CHECK(view_sets >= 1, "view_sets must be >= 1, got ", view_sets);
  SYMFM6D_CHECK(visib_delta_m >= 0, "visib_delta_m must be >= 0, got ", visib_delta_m);
  SYMFM6D_CHECK(light_min_height_m > 0 && light_max_height_m >= light_min_height_m,
                "light_min_height_m/light_max_height_m must satisfy 0 < min <= max");
  SYMFM6D_CHECK(light_radius_m >= 0, "light_radius_m must be >= 0");
  SYMFM6D_CHECK(shadow_map_size >= 16 && shadow_map_size <= 8192,
                "light.shadow_map_size must be in [16, 8192], got ", shadow_map_size);
  SYMFM6D_CHECK(shadow_bias_m >= 0, "light.shadow_bias_m must be >= 0, got ", shadow_bias_m);
}

SceneAssets MakeSceneAssets(const SceneOptions& options, uint64_t seed) {
  options.Check();
  cv::RNG rng(core::DeriveSeed(seed, 0xA55E7));
  SceneAssets assets;
  for (int kind = 0; kind < 3; ++kind) {
    assets.tables.push_back(MakeTexturedQuad(options.table.size_x, options.table.size_y,
                                             TableTexture(kind, 256, rng),
                                             options.table.texture_tile_m));
    assets.backgrounds.push_back(Background(options.width, options.height, rng));
  }
  return assets;
}

void ApplyDepthNoise(cv::Mat& depth, const DepthNoiseOptions& options, uint64_t seed) {
  SYMFM6D_CHECK(depth.type() == CV_32FC1, "ApplyDepthNoise: depth must be CV_32FC1");
  options.Check();
  if (!options.enabled) return;
  core::Rng rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const cv::Mat clean = depth.clone();
  const float jump = static_cast<float>(options.edge_jump_m);
  for (int y = 0; y < depth.rows; ++y) {
    float* out = depth.ptr<float>(y);
    const float* row = clean.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const float z = row[x];
      if (!(z > 0)) continue;
      bool edge = false;
      const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4 && !edge; ++k) {
        const int nx = x + dx[k], ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= depth.cols || ny >= depth.rows) continue;
        edge = std::abs(clean.at<float>(ny, nx) - z) > jump;
      }
      if (edge && unit(rng) < options.edge_dropout) {
        out[x] = 0.0f;
        continue;
      }
      out[x] = std::max(0.0f, z + static_cast<float>(options.sigma_per_m2) * z * z * normal(rng));
    }
  }
}

SyntheticScene GenerateScene(const std::vector<CatalogueObject>& catalogue,
                             const SceneAssets& assets,
                             const SceneOptions& options,
                             uint64_t seed) {
  options.Check();
  SYMFM6D_CHECK(!assets.tables.empty() && !assets.backgrounds.empty(),
                "GenerateScene: no scene assets (call MakeSceneAssets)");
  const geometry::PinholeCamera camera = options.Camera();
  SyntheticScene scene;
  core::Timer timer;
  scene.objects =
      PlaceObjects(catalogue, options.placement, options.table, core::DeriveSeed(seed, 1));
  scene.timing.placement_s = timer.ElapsedSeconds();

  core::Rng rng(core::DeriveSeed(seed, 2));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double angle = 2 * M_PI * unit(rng), radius = options.light_radius_m * std::sqrt(unit(rng));
  scene.light.position_in_world =
      Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle),
                      options.light_min_height_m +
                          (options.light_max_height_m - options.light_min_height_m) * unit(rng));
  for (int c = 0; c < 3; ++c) scene.light.colour[c] = 0.85 + 0.3 * unit(rng);
  scene.light.ambient = 0.25 + 0.2 * unit(rng);
  scene.light.diffuse = 0.6 + 0.3 * unit(rng);
  const size_t table_index =
      static_cast<size_t>(unit(rng) * assets.tables.size()) % assets.tables.size();
  const size_t background_index =
      static_cast<size_t>(unit(rng) * assets.backgrounds.size()) % assets.backgrounds.size();
  RenderOptions render_options;
  render_options.background = assets.backgrounds[background_index];
  SYMFM6D_CHECK(render_options.background.cols == camera.width &&
                    render_options.background.rows == camera.height,
                "GenerateScene: the scene assets were made for another image size");

  std::vector<RenderInstance> instances;
  instances.push_back({&assets.tables[table_index], geometry::Rigid3d(), -1});
  for (size_t k = 0; k < scene.objects.size(); ++k) {
    const PlacedObject& object = scene.objects[k];
    instances.push_back(
        {&catalogue.at(object.catalogue_index).render, object.world_from_obj, static_cast<int>(k)});
  }
  // The objects shadow the table and each other (the table, below them all, shadows nothing).
  timer.Restart();
  ShadowMap shadow;
  if (options.shadows) {
    const std::vector<RenderInstance> occluders(instances.begin() + 1, instances.end());
    shadow =
        RenderShadowMap(occluders, scene.light, options.shadow_map_size, options.shadow_bias_m);
    render_options.shadow = &shadow;
  }
  scene.timing.render_s += timer.ElapsedSeconds();

  int view_index = 0;
  for (int set = 0; set < options.view_sets; ++set) {
    for (const RigCamera& rig_camera : MakeRig(options.rig, core::DeriveSeed(seed, 100 + set))) {
      SceneView view;
      view.camera = camera;
      view.cam_from_world = rig_camera.cam_from_world;
      view.annotated_cam_from_world = rig_camera.annotated_cam_from_world;
      timer.Restart();
      RenderResult images =
          Render(camera, view.cam_from_world, instances, scene.light, render_options);
      scene.timing.render_s += timer.ElapsedSeconds();
      timer.Restart();
      view.rgb = std::move(images.rgb);
      view.depth = std::move(images.depth);
      view.instance = std::move(images.instance);
      ApplyDepthNoise(view.depth, options.noise, core::DeriveSeed(seed, 1000 + view_index));
      for (size_t k = 0; k < scene.objects.size(); ++k) {
        const PlacedObject& object = scene.objects[k];
        // The same product as in Render, so unoccluded silhouette depths equal the scene's.
        const geometry::Rigid3d cam_from_obj = view.cam_from_world * object.world_from_obj;
        view.objects.push_back(AnnotateObject(camera, cam_from_obj,
                                              catalogue[object.catalogue_index].render, view.depth,
                                              options, object.obj_id));
      }
      scene.timing.annotate_s += timer.ElapsedSeconds();
      scene.views.push_back(std::move(view));
      ++view_index;
    }
  }
  return scene;
}

cv::Mat MakePreviewSheet(const SyntheticScene& scene, int max_views) {
  SYMFM6D_CHECK(!scene.views.empty(), "MakePreviewSheet: the scene has no views");
  const int views = std::min<int>(max_views, static_cast<int>(scene.views.size()));
  const int w = scene.views[0].rgb.cols, h = scene.views[0].rgb.rows;
  const double scale = w > 320 ? 320.0 / w : 1.0;
  const int tw = static_cast<int>(std::lround(w * scale)),
            th = static_cast<int>(std::lround(h * scale));
  cv::Mat sheet(th * views, tw * 3, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int v = 0; v < views; ++v) {
    const SceneView& view = scene.views[v];
    double zmin = 0, zmax = 0;
    cv::Mat valid = view.depth > 0;
    cv::minMaxLoc(view.depth, &zmin, &zmax, nullptr, nullptr, valid);
    cv::Mat grey(h, w, CV_8UC1, cv::Scalar(0));
    if (zmax > zmin) {
      view.depth.convertTo(grey, CV_8UC1, 255.0 / (zmax - zmin), -255.0 * zmin / (zmax - zmin));
    }
    cv::Mat coloured_bgr, coloured;
    cv::applyColorMap(grey, coloured_bgr, cv::COLORMAP_TURBO);
    cv::cvtColor(coloured_bgr, coloured, cv::COLOR_BGR2RGB);
    coloured.setTo(cv::Scalar(0, 0, 0), ~valid);
    std::vector<cv::Vec3b> palette;
    for (size_t k = 0; k <= view.objects.size(); ++k) {
      palette.push_back(LabelColour(static_cast<int>(k)));
    }
    cv::Mat labels(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y) {
      const int32_t* ids = view.instance.ptr<int32_t>(y);
      cv::Vec3b* out = labels.ptr<cv::Vec3b>(y);
      for (int x = 0; x < w; ++x) {
        const int id = ids[x];
        out[x] =
            id >= 0 && id < static_cast<int>(palette.size()) ? palette[id] : cv::Vec3b(0, 0, 0);
      }
    }
    const cv::Mat tiles[3] = {view.rgb, coloured, labels};
    for (int c = 0; c < 3; ++c) {
      cv::Mat target = sheet(cv::Rect(c * tw, v * th, tw, th));
      cv::resize(tiles[c], target, cv::Size(tw, th), 0, 0,
                 c == 2 ? cv::INTER_NEAREST : cv::INTER_AREA);
    }
  }
  return sheet;
}

}  // namespace symfm6d::render
