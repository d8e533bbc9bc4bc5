// Turns N calibrated RGB-D views of one scene into everything the network consumes: the fused
// point cloud in view 0's frame with its features, the sampled pixels, the RandLA-Net pyramid,
// the fusion indices and the per-point targets (docs/method.md §1.4, §2, §3).
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/preprocess/depth_fill.h"
#include "symfm6d/preprocess/neighbours.h"
#include "symfm6d/preprocess/normals.h"
#include "symfm6d/preprocess/sampling.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace symfm6d::preprocess {

/// One view as read from disk.
struct ViewInput {
  cv::Mat rgb;    ///< CV_8UC3, RGB order.
  cv::Mat depth;  ///< CV_32F metres, 0 = missing.
  cv::Mat
      object_index;  ///< CV_32S: index into the sample's objects, −1 = background (may be empty).
  geometry::PinholeCamera camera;
  geometry::Rigid3d world_from_cam;  ///< Identity for a single view.
};

struct SampleOptions {
  PointSamplingOptions sampling;
  PyramidOptions pyramid;  ///< stride_sub_sampling is set from the number of views.
  FusionOptions fusion;
  DepthFillOptions fill;
  NormalOptions normals;
  bool fill_depth = true;      ///< ip_basic filling on every frame, as the reference.
  bool rotate_normals = true;  ///< Express every view's normals in view 0's frame.
  int num_hypotheses = 16;     ///< Symmetry hypothesis slots.
  void Check() const;
};

/// Everything one sample feeds the network; V views, N points per view, M = V·N.
struct Sample {
  int num_views = 0, points_per_view = 0, width = 0, height = 0;
  std::vector<cv::Mat> rgb;  ///< V images, CV_8UC3 RGB (the network takes 0–255).
  Eigen::Matrix3Xf points;   ///< 3×M, view 0's frame, view-major.
  Eigen::MatrixXf features;  ///< 9×M: xyz (m) | rgb (0–255) | normal, as cld_rgb_nrm.
  std::vector<std::vector<int32_t>> choose;  ///< V × N pixel indices (row-major) per view.
  PointPyramid pyramid;
  FusionIndices fusion;
  PointTargets targets;
};

/// Builds a sample. Each view's depth is filled (optional), back-projected, transformed into
/// view 0's frame; N pixels with depth are sampled per view; view 0's ground truth `objects`
/// give the targets of every point through the views' object_index images. Returns nullopt when
/// a view has fewer than sampling.min_points valid pixels (the reference resamples in training);
/// throws on inconsistent inputs (sizes, types), naming the view.
std::optional<Sample> BuildSample(const std::vector<ViewInput>& views,
                                  const std::vector<ObjectTarget>& objects,
                                  const SampleOptions& options,
                                  std::mt19937_64& rng);

}  // namespace symfm6d::preprocess
