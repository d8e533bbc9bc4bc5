// Photometric and depth augmentation of training views (docs/method.md §2, "Augmentation"):
// torchvision-style ColorJitter, the reference's rgb_add_noise (HSV scaling, sharpening, motion
// and Gaussian blur, Gaussian pixel noise) and optional depth noise. No geometric augmentation.
// Everything is driven by the caller's generator, so a seed gives the same images.
#pragma once

#include <opencv2/core.hpp>

#include <random>

namespace symfm6d::preprocess {

struct AugmentOptions {
  // torchvision ColorJitter(0.2, 0.2, 0.2, 0.05) as the reference applies to all YCB train images:
  // brightness, contrast and saturation factors ~ U[max(0, 1 − x), 1 + x], hue shift ~ U[−h, h]
  // (fraction of a turn), applied in a random order.
  bool color_jitter = true;
  double brightness = 0.2, contrast = 0.2, saturation = 0.2, hue = 0.05;
  // The reference's rgb_add_noise: HSV S × U[1.25, 1.45] and V × U[1.15, 1.35] always;
  // sharpening p 0.2; motion blur p 0.2 (angle U[0, 360), length 1..15); Gaussian blur p 0.2
  // (3×3 w.p. 0.8 else 5×5, σ U[0, 1)); Gaussian noise σ = randint(15) w.p. 0.8 else randint(25);
  // extra N(0, 7) noise p 0.2.
  bool rgb_noise = true;
  // Depth noise: Gaussian sigma = depth_sigma_per_m2 * z^2 on valid pixels (0 = off).
  double depth_sigma_per_m2 = 0;
  /// Throws core::Error naming the key on a negative or non-finite value (hue must be <= 0.5).
  void Check() const;
};

/// Augments a CV_8UC3 RGB image in place (colour jitter, then rgb_add_noise, as enabled). With
/// both disabled the image is left untouched and `rng` is not used.
void AugmentRgb(cv::Mat& rgb, const AugmentOptions& options, std::mt19937_64& rng);

/// Adds depth noise to a CV_32FC1 depth image (metres) in place; 0 (missing) stays 0 and a valid
/// depth stays positive. Nothing happens (and `rng` is not used) when depth_sigma_per_m2 is 0.
void AugmentDepth(cv::Mat& depth, const AugmentOptions& options, std::mt19937_64& rng);

}  // namespace symfm6d::preprocess
