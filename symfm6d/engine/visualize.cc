#include "symfm6d/engine/visualize.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/io/plot.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <map>

namespace symfm6d::engine {

cv::Scalar ClassColour(int class_id) {
  // Golden-angle hues: neighbouring ids get distant colours.
  const double hue = std::fmod(class_id * 137.508, 360.0);
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue / 2.0, 220, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

namespace {

std::vector<cv::Point> Project(const geometry::PinholeCamera& camera,
                               const geometry::Rigid3d& cam_from_obj,
                               const Eigen::Matrix3Xd& points) {
  std::vector<cv::Point> out;
  out.reserve(static_cast<size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = cam_from_obj * Eigen::Vector3d(points.col(i));
    if (p.z() <= 1e-6) continue;
    out.emplace_back(static_cast<int>(std::lround(camera.fx * p.x() / p.z() + camera.cx)),
                     static_cast<int>(std::lround(camera.fy * p.y() / p.z() + camera.cy)));
  }
  return out;
}

}  // namespace

void DrawPoseOverlay(cv::Mat& bgr,
                     const geometry::PinholeCamera& camera,
                     const std::vector<OverlayObject>& objects) {
  SYMFM6D_CHECK(bgr.type() == CV_8UC3, "DrawPoseOverlay: the image must be CV_8UC3");
  const int scale = std::max(1, bgr.cols / 320);
  for (const OverlayObject& object : objects) {
    const cv::Scalar colour = ClassColour(object.class_id);
    if (object.model_points != nullptr && object.model_points->cols() > 0) {
      const std::vector<cv::Point> pixels =
          Project(camera, object.cam_from_obj, *object.model_points);
      if (pixels.size() >= 3) {
        std::vector<cv::Point> hull;
        cv::convexHull(pixels, hull);
        if (object.ground_truth) {
          cv::polylines(bgr, hull, true, cv::Scalar(255, 255, 255), scale, cv::LINE_AA);
        } else {
          cv::polylines(bgr, hull, true, colour, 2 * scale, cv::LINE_AA);
        }
      }
    }
    if (object.keypoints != nullptr && !object.ground_truth) {
      for (const cv::Point& p : Project(camera, object.cam_from_obj, *object.keypoints)) {
        cv::circle(bgr, p, 2 * scale, colour, cv::FILLED, cv::LINE_AA);
        cv::circle(bgr, p, 2 * scale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      }
    }
  }
}

cv::Mat RenderOverlay(const cv::Mat& rgb,
                      const geometry::PinholeCamera& camera,
                      const std::vector<OverlayObject>& objects,
                      int min_width) {
  SYMFM6D_CHECK(rgb.type() == CV_8UC3 && !rgb.empty(), "RenderOverlay: the image must be CV_8UC3");
  const int factor = std::max(1, (min_width + rgb.cols - 1) / rgb.cols);
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (factor > 1) cv::resize(bgr, bgr, {}, factor, factor, cv::INTER_NEAREST);
  // Pixel centres: pixel u of the original spans [factor·u, factor·(u+1)) of the enlarged image.
  geometry::PinholeCamera scaled = camera;
  scaled.fx *= factor;
  scaled.fy *= factor;
  scaled.cx = (camera.cx + 0.5) * factor - 0.5;
  scaled.cy = (camera.cy + 0.5) * factor - 0.5;
  scaled.width = bgr.cols;
  scaled.height = bgr.rows;
  DrawPoseOverlay(bgr, scaled, objects);
  return bgr;
}

std::string WriteTrainingCurves(const std::string& run_dir) {
  const std::string path = run_dir + "/metrics.jsonl";
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), "cannot read '", path, "'");
  std::map<std::string, io::PlotSeries> train;
  io::PlotSeries val_loss{"validation loss", {}, {}}, val_metric{"validation ADD-S AUC", {}, {}};
  std::vector<double> epoch_end_step;
  std::string line;
  int line_no = 0;
  double last_step = 0;
  while (std::getline(file, line)) {
    ++line_no;
    if (line.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      SYMFM6D_THROW(path, ":", line_no, ": not JSON (", e.what(), ")");
    }
    if (j.contains("step") && j.contains("loss")) {
      last_step = j["step"].get<double>();
      for (const char* key : {"loss", "seg", "kp", "ctr"}) {
        if (!j.contains(key)) continue;
        io::PlotSeries& s = train[key];
        s.name = std::string(key) == "loss" ? "total (weighted)" : key;
        s.x.push_back(last_step);
        s.y.push_back(j[key].get<double>());
      }
    } else if (j.contains("validation_loss")) {
      val_loss.x.push_back(last_step);
      val_loss.y.push_back(j["validation_loss"].get<double>());
      val_metric.x.push_back(last_step);
      val_metric.y.push_back(j["validation_metric"].get<double>());
    }
  }
  SYMFM6D_CHECK(!train.empty(), path, ": no training steps recorded");
  // Exponential moving average, so the trend is visible through per-sample noise.
  io::LinePlot losses;
  losses.title = "training loss (EMA 0.9)";
  losses.x_label = "step";
  losses.y_label = "loss";
  losses.log_y = true;
  for (const char* key : {"loss", "seg", "kp", "ctr"}) {
    if (train.count(key) == 0) continue;
    io::PlotSeries s = train[key];
    double ema = s.y.empty() ? 0.0 : s.y[0];
    for (double& y : s.y) y = ema = 0.9 * ema + 0.1 * y;
    losses.series.push_back(s);
  }
  if (!val_loss.x.empty()) losses.series.push_back(val_loss);
  cv::Mat top = io::RenderLinePlot(losses);
  cv::Mat sheet = top;
  if (!val_metric.x.empty()) {
    io::LinePlot metric;
    metric.title = "validation ADD-S AUC (pooled)";
    metric.x_label = "step";
    metric.y_label = "AUC %";
    metric.y_min = 0.0;
    metric.y_max = 100.0;
    metric.series.push_back(val_metric);
    cv::vconcat(top, io::RenderLinePlot(metric), sheet);
  }
  const std::string out = run_dir + "/curves.png";
  io::WriteImageAtomic(out, sheet);
  return out;
}

}  // namespace symfm6d::engine
