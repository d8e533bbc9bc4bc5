#include "symfm6d/preprocess/augment.h"

#include "symfm6d/core/check.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace symfm6d::preprocess {

void AugmentOptions::Check() const {
  auto check_factor = [](double value, const char* key) {
    SYMFM6D_CHECK(std::isfinite(value) && value >= 0, "AugmentOptions.", key,
                  " must be finite and >= 0, got ", value);
  };
  check_factor(brightness, "brightness");
  check_factor(contrast, "contrast");
  check_factor(saturation, "saturation");
  check_factor(hue, "hue");
  SYMFM6D_CHECK(hue <= 0.5, "AugmentOptions.hue must be <= 0.5 (a fraction of a turn), got ", hue);
  check_factor(depth_sigma_per_m2, "depth_sigma_per_m2");
}

namespace {

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

bool Chance(std::mt19937_64& rng, double probability) {
  return Uniform(rng, 0.0, 1.0) < probability;
}

int RandInt(std::mt19937_64& rng, int upper_exclusive) {
  return std::uniform_int_distribution<int>(0, upper_exclusive - 1)(rng);
}

// Luma of an RGB float image (ITU-R 601, as torchvision's rgb_to_grayscale).
cv::Mat Gray(const cv::Mat& rgb_float) {
  cv::Mat gray;
  cv::transform(rgb_float, gray, cv::Matx13f(0.299f, 0.587f, 0.114f));
  return gray;
}

void Clamp01(cv::Mat& image) {
  cv::max(image, 0.0, image);
  cv::min(image, 1.0, image);
}

// torchvision ColorJitter on a CV_32FC3 RGB image in [0, 1].
void ColorJitter(cv::Mat& image, const AugmentOptions& options, std::mt19937_64& rng) {
  auto factor = [&](double amount) {
    return amount > 0 ? Uniform(rng, std::max(0.0, 1.0 - amount), 1.0 + amount) : 1.0;
  };
  const double brightness = factor(options.brightness);
  const double contrast = factor(options.contrast);
  const double saturation = factor(options.saturation);
  const double hue = options.hue > 0 ? Uniform(rng, -options.hue, options.hue) : 0.0;
  std::array<int, 4> order = {0, 1, 2, 3};
  std::shuffle(order.begin(), order.end(), rng);
  for (const int step : order) {
    switch (step) {
      case 0:
        if (brightness != 1.0) {
          image *= brightness;
          Clamp01(image);
        }
        break;
      case 1:
        if (contrast != 1.0) {
          const double mean = cv::mean(Gray(image))[0];
          image = image * contrast + cv::Scalar::all((1.0 - contrast) * mean);
          Clamp01(image);
        }
        break;
      case 2:
        if (saturation != 1.0) {
          cv::Mat gray3;
          cv::cvtColor(Gray(image), gray3, cv::COLOR_GRAY2RGB);
          cv::addWeighted(image, saturation, gray3, 1.0 - saturation, 0.0, image);
          Clamp01(image);
        }
        break;
      default:
        if (hue != 0.0) {
          cv::Mat hsv;
          cv::cvtColor(image, hsv, cv::COLOR_RGB2HSV);  // H in degrees [0, 360).
          const float shift = static_cast<float>(hue * 360.0);
          for (int r = 0; r < hsv.rows; ++r) {
            cv::Vec3f* row = hsv.ptr<cv::Vec3f>(r);
            for (int c = 0; c < hsv.cols; ++c) {
              float h = std::fmod(row[c][0] + shift, 360.f);
              if (h < 0) h += 360.f;
              row[c][0] = h;
            }
          }
          cv::cvtColor(hsv, image, cv::COLOR_HSV2RGB);
          Clamp01(image);
        }
        break;
    }
  }
}

// A normalised line kernel of `length` pixels through the centre at `angle_deg`.
cv::Mat MotionKernel(int length, double angle_deg) {
  const int size = 2 * (length / 2) + 1;
  cv::Mat kernel = cv::Mat::zeros(size, size, CV_32F);
  const double centre = (size - 1) / 2.0;
  const double a = angle_deg * CV_PI / 180.0;
  const double dx = std::cos(a), dy = std::sin(a);
  const int samples = 4 * size;
  for (int i = 0; i <= samples; ++i) {
    const double s = (length - 1) * (static_cast<double>(i) / samples - 0.5);
    const int x = static_cast<int>(std::lround(centre + s * dx));
    const int y = static_cast<int>(std::lround(centre + s * dy));
    if (x >= 0 && x < size && y >= 0 && y < size) kernel.at<float>(y, x) = 1.f;
  }
  kernel /= cv::sum(kernel)[0];
  return kernel;
}

void AddGaussianNoise(cv::Mat& image_u8, double sigma, std::mt19937_64& rng) {
  if (sigma <= 0) return;
  cv::RNG noise_rng(static_cast<uint64_t>(rng()) | 1u);
  cv::Mat noise(image_u8.size(), CV_32FC3);
  noise_rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat image;
  image_u8.convertTo(image, CV_32FC3);
  image += noise;
  image.convertTo(image_u8, CV_8UC3);  // Rounds and saturates to [0, 255].
}

// The reference's rgb_add_noise on a CV_8UC3 RGB image.
void RgbAddNoise(cv::Mat& image, std::mt19937_64& rng) {
  {
    const double s_scale = Uniform(rng, 1.25, 1.45);
    const double v_scale = Uniform(rng, 1.15, 1.35);
    cv::Mat hsv;
    cv::cvtColor(image, hsv, cv::COLOR_RGB2HSV);
    std::vector<cv::Mat> channels;
    cv::split(hsv, channels);
    channels[1].convertTo(channels[1], CV_8U, s_scale);  // Saturates at 255.
    channels[2].convertTo(channels[2], CV_8U, v_scale);
    cv::merge(channels, hsv);
    cv::cvtColor(hsv, image, cv::COLOR_HSV2RGB);
  }
  if (Chance(rng, 0.2)) {  // Sharpen: a Laplacian-like kernel normalised to sum 1.
    cv::Mat kernel(3, 3, CV_32F, cv::Scalar(-1.f));
    kernel.at<float>(1, 1) = static_cast<float>(Uniform(rng, 9.0, 12.0));
    kernel /= cv::sum(kernel)[0];
    cv::filter2D(image, image, -1, kernel);
  }
  if (Chance(rng, 0.2)) {  // Linear motion blur.
    const double angle = Uniform(rng, 0.0, 360.0);
    const int length = 1 + RandInt(rng, 15);
    if (length > 1) cv::filter2D(image, image, -1, MotionKernel(length, angle));
  }
  if (Chance(rng, 0.2)) {
    const int size = Chance(rng, 0.8) ? 3 : 5;
    cv::GaussianBlur(image, image, cv::Size(size, size), Uniform(rng, 0.0, 1.0));
  }
  const int sigma = Chance(rng, 0.8) ? RandInt(rng, 15) : RandInt(rng, 25);
  AddGaussianNoise(image, sigma, rng);
  if (Chance(rng, 0.2)) AddGaussianNoise(image, 7.0, rng);
}

}  // namespace

void AugmentRgb(cv::Mat& rgb, const AugmentOptions& options, std::mt19937_64& rng) {
  options.Check();
  SYMFM6D_CHECK(rgb.type() == CV_8UC3, "AugmentRgb: the image must be CV_8UC3 RGB");
  if (rgb.empty()) return;
  if (options.color_jitter && (options.brightness > 0 || options.contrast > 0 ||
                               options.saturation > 0 || options.hue > 0)) {
    cv::Mat image;
    rgb.convertTo(image, CV_32FC3, 1.0 / 255.0);
    ColorJitter(image, options, rng);
    image.convertTo(rgb, CV_8UC3, 255.0);
  }
  if (options.rgb_noise) RgbAddNoise(rgb, rng);
}

void AugmentDepth(cv::Mat& depth, const AugmentOptions& options, std::mt19937_64& rng) {
  options.Check();
  SYMFM6D_CHECK(depth.type() == CV_32FC1, "AugmentDepth: the depth must be CV_32FC1 metres");
  if (options.depth_sigma_per_m2 <= 0 || depth.empty()) return;
  cv::RNG noise_rng(static_cast<uint64_t>(rng()) | 1u);
  cv::Mat unit(depth.size(), CV_32FC1);
  noise_rng.fill(unit, cv::RNG::NORMAL, 0.0, 1.0);
  const float k = static_cast<float>(options.depth_sigma_per_m2);
  for (int r = 0; r < depth.rows; ++r) {
    float* row = depth.ptr<float>(r);
    const float* n = unit.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const float z = row[c];
      if (!(z > 0.f)) continue;
      const float noisy = z + k * z * z * n[c];
      if (noisy > 0.f) row[c] = noisy;
    }
  }
}

}  // namespace symfm6d::preprocess
