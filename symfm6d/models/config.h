// Model configuration files (configs/model/*.yaml) → ModelOptions.
//
// Keys (all optional; defaults are ModelOptions' and model "symfm6d"): model, n_classes,
// n_keypoints, resnet_depth, randla_widths (list of 4), point_features, knn, head_width,
// psp_dropout, up_dropout. An unknown key is an error that names it and the nearest valid key.
#pragma once

#include "symfm6d/models/options.h"

#include <string>
#include <vector>

namespace symfm6d::models {

/// A model configuration: registry name (see CreateModel) and options.
struct ModelConfig {
  std::string model = "symfm6d";
  ModelOptions options;
};

/// The keys a model configuration may hold, in file order.
std::vector<std::string> ModelConfigKeys();

/// Parses YAML text (a mapping). `source` names the text in errors (a path). Throws
/// symfm6d::core::Error naming the source and the key for unknown keys (with the nearest valid
/// one), wrong types, and invalid values (ValidateModelOptions, unknown model name).
ModelConfig ParseModelConfig(const std::string& yaml_text, const std::string& source = "<string>");

/// Reads and parses `path` (throws naming it when it cannot be read).
ModelConfig LoadModelConfig(const std::string& path);

}  // namespace symfm6d::models
