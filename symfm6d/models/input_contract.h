// The input contract between preprocessing and the network: the numbers that tie the point
// pyramid, the fusion indices and the point features to the network's input tensors
// (models::ModelInput), derived from the model options in one place, InputContractOf.
// Preprocessing is configured from it (data::ApplyInputContract), data::ToBatch checks every
// sample against it before it reads a single index, and engine::ExperimentConfig refuses a
// configuration that breaks it when the configuration is loaded.
#pragma once

#include "symfm6d/models/options.h"

#include <array>
#include <cstdint>

namespace symfm6d::models {

/// Encoder layers of the point stream (and CNN encoder stages).
inline constexpr int kNumLayers = 4;
/// Decoder stages with fusion.
inline constexpr int kNumUpFusions = 3;
/// CNN strides of the encoder stages (`ds_sr`) and of the fused decoder stages.
inline constexpr std::array<int64_t, kNumLayers> kEncoderStrides = {4, 8, 8, 8};
inline constexpr std::array<int64_t, kNumUpFusions> kDecoderStrides = {4, 2, 2};
/// Features per point that preprocessing builds: xyz (m), rgb (0–255), normal.
inline constexpr int64_t kPreprocessedPointFeatures = 9;

struct InputContract {
  /// K: neighbours of every point (cld_nei_idx, cld_sub_idx) and pixels of every point (r2p).
  int64_t knn = 16;
  /// Layer i + 1 keeps N_i / sub_sampling of layer i's N_i points.
  int64_t sub_sampling = 4;
  /// C_in: rows of cld_rgb_nrm.
  int64_t point_features = kPreprocessedPointFeatures;
  static constexpr int kLayers = kNumLayers;
  std::array<int64_t, kNumLayers> encoder_strides = kEncoderStrides;
  std::array<int64_t, kNumUpFusions> decoder_strides = kDecoderStrides;

  /// sub_sampling^kLayers: every view's points must be a multiple of it, so that each layer
  /// keeps the same share of every view.
  int64_t PointsPerViewMultiple() const;
  /// Points in the last layer's kept set (the network's coarsest points) for `points` in layer 0.
  int64_t LastLayerPoints(int64_t points) const;
  /// Throws naming the model key when a value cannot work (knn, sub_sampling < 1 or
  /// point_features other than the 9 that preprocessing builds).
  void Check() const;
};

/// The contract of a network built with `options`.
InputContract InputContractOf(const ModelOptions& options);

}  // namespace symfm6d::models
