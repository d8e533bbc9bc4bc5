// SIFT-FPS keypoints as FFB6D defines them (docs/method.md §1.5): render the textured
// model from many viewpoints, detect SIFT keypoints in the images (OpenCV), lift them onto the
// surface through the rendered depth, and farthest-point-sample the keypoints among those
// surface points. Textured detail attracts the keypoints, where plain FPS on the surface ignores
// the texture. Falls back to FPS on the surface (mesh::FpsKeypoints) when too few SIFT points
// are found (an untextured, featureless mesh).
//
// Frames and units: object frame, metres.
#pragma once

#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh.h"

#include <cstdint>

namespace symfm6d::render {

struct SiftFpsOptions {
  int num_keypoints = 8;
  int num_views = 60;        ///< Viewpoints on a Fibonacci sphere around the object.
  int image_size = 320;      ///< Square renderings, pixels; the object fills about 90 %.
  int min_sift_points = 40;  ///< Fewer lifted SIFT points: fall back to FPS on the surface.
  int fps_samples = 10000;   ///< Surface samples of the FPS fallback.
  uint64_t seed = 0;         ///< The FPS fallback's surface sampling.
  void Check() const;
};

struct SiftFpsResult {
  mesh::ObjectKeypoints keypoints;  ///< Keypoints, bounding-box centre and corners.
  int sift_points = 0;              ///< SIFT detections lifted onto the surface, all views.
  bool fell_back = false;           ///< true: too few SIFT points, the keypoints are plain FPS.
};

/// SIFT-FPS keypoints of `mesh` (checked). Deterministic.
SiftFpsResult SiftFpsKeypoints(const mesh::Mesh& mesh, const SiftFpsOptions& options = {});

}  // namespace symfm6d::render
