#include "symfm6d/models/config.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/text.h"
#include "symfm6d/models/network.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace symfm6d::models {
namespace {

template <typename T>
T As(const YAML::Node& node, const std::string& key, const std::string& source) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception& e) {
    SYMFM6D_THROW(source, ": key '", key, "' has the wrong type (", e.msg, ")");
  }
}

}  // namespace

std::vector<std::string> ModelConfigKeys() {
  return {"model",          "n_classes",       "n_keypoints", "resnet_depth", "randla_widths",
          "point_features", "point_rgb_scale", "knn",         "sub_sampling", "head_width",
          "head_xyz",       "psp_dropout",     "up_dropout"};
}

ModelConfig ParseModelConfig(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    SYMFM6D_THROW(source, ": invalid YAML: ", e.what());
  }
  ModelConfig config;
  if (root.IsNull()) return config;
  SYMFM6D_CHECK(root.IsMap(), source, ": a model configuration must be a YAML mapping");
  const std::vector<std::string> valid = ModelConfigKeys();
  ModelOptions& o = config.options;
  for (const auto& item : root) {
    const std::string key = As<std::string>(item.first, "?", source);
    const YAML::Node& value = item.second;
    if (key == "model") {
      config.model = As<std::string>(value, key, source);
    } else if (key == "n_classes") {
      o.n_classes(As<int64_t>(value, key, source));
    } else if (key == "n_keypoints") {
      o.n_keypoints(As<int64_t>(value, key, source));
    } else if (key == "resnet_depth") {
      o.resnet_depth(As<int64_t>(value, key, source));
    } else if (key == "randla_widths") {
      o.randla_widths(As<std::vector<int64_t>>(value, key, source));
    } else if (key == "point_features") {
      o.point_features(As<int64_t>(value, key, source));
    } else if (key == "knn") {
      o.knn(As<int64_t>(value, key, source));
    } else if (key == "sub_sampling") {
      o.sub_sampling(As<int64_t>(value, key, source));
    } else if (key == "point_rgb_scale") {
      o.point_rgb_scale(As<double>(value, key, source));
    } else if (key == "head_xyz") {
      o.head_xyz(As<bool>(value, key, source));
    } else if (key == "head_width") {
      o.head_width(As<int64_t>(value, key, source));
    } else if (key == "psp_dropout") {
      o.psp_dropout(As<double>(value, key, source));
    } else if (key == "up_dropout") {
      o.up_dropout(As<double>(value, key, source));
    } else {
      SYMFM6D_THROW(source, ": unknown key '", key, "' (did you mean '",
                    core::NearestKey(key, valid), "'?)");
    }
  }
  const std::vector<std::string> names = ModelNames();
  SYMFM6D_CHECK(std::find(names.begin(), names.end(), config.model) != names.end(), source,
                ": unknown model '", config.model, "'");
  try {
    ValidateModelOptions(o);
  } catch (const core::Error& e) {
    SYMFM6D_THROW(source, ": ", e.what());
  }
  config.options.multi_view(config.model != "ffb6d");
  return config;
}

ModelConfig LoadModelConfig(const std::string& path) {
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), "cannot read model configuration '", path, "'");
  std::stringstream text;
  text << file.rdbuf();
  return ParseModelConfig(text.str(), path);
}

}  // namespace symfm6d::models
