// Pictures of results: pose overlays on the input views and training curves of a run.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace symfm6d::engine {

/// One object to draw: its model points and keypoints (object frame, metres) and its pose in
/// the drawn view's camera frame.
struct OverlayObject {
  int class_id = 0;
  geometry::Rigid3d cam_from_obj;
  const Eigen::Matrix3Xd* model_points = nullptr;
  const Eigen::Matrix3Xd* keypoints = nullptr;
  bool ground_truth = false;  ///< Drawn thin and white-edged; estimates thick in class colour.
};

/// The colour (BGR) of a class, distinct for neighbouring ids.
cv::Scalar ClassColour(int class_id);

/// Draws onto `bgr` (CV_8UC3): for every object the outline of its projected model points
/// (convex hull) and its keypoints as filled circles. Points behind the camera are skipped.
void DrawPoseOverlay(cv::Mat& bgr,
                     const geometry::PinholeCamera& camera,
                     const std::vector<OverlayObject>& objects);

/// `rgb` (CV_8UC3 RGB) as BGR with the objects drawn in, enlarged by an integer factor (nearest
/// neighbour) to at least `min_width` pixels so small views stay legible.
cv::Mat RenderOverlay(const cv::Mat& rgb,
                      const geometry::PinholeCamera& camera,
                      const std::vector<OverlayObject>& objects,
                      int min_width = 480);

/// Reads RUN_DIR/metrics.jsonl (written by the trainer) and writes RUN_DIR/curves.png: the
/// training loss (and its terms) per step, smoothed, on a log scale, and the validation loss and
/// ADD-S AUC per epoch. Throws naming the file when it is missing or malformed. Returns the path.
std::string WriteTrainingCurves(const std::string& run_dir);

}  // namespace symfm6d::engine
