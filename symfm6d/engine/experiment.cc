#include "symfm6d/engine/experiment.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/text.h"
#include "symfm6d/data/tensors.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

namespace symfm6d::engine {
namespace {

using Setter = std::function<void(const YAML::Node&, ExperimentConfig&)>;

template <typename T>
T As(const YAML::Node& node, const std::string& key, const std::string& source) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception& e) {
    SYMFM6D_THROW(source, ": key '", key, "' has the wrong type or value (", e.msg,
                  node.IsScalar() ? ", got '" + node.Scalar() + "'" : std::string(), ")");
  }
}

std::string ReadText(const std::string& path, const char* what) {
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), "cannot read ", what, " '", path, "'");
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

TrainerOptions::Schedule ParseSchedule(const std::string& name, const std::string& source) {
  if (name == "constant") return TrainerOptions::Schedule::kConstant;
  if (name == "cyclic") return TrainerOptions::Schedule::kCyclic;
  if (name == "plateau") return TrainerOptions::Schedule::kPlateau;
  if (name == "cosine") return TrainerOptions::Schedule::kCosine;
  SYMFM6D_THROW(source, ": train.schedule must be constant, cyclic, plateau or cosine, got '", name,
                "'");
}

const char* ScheduleName(TrainerOptions::Schedule s) {
  switch (s) {
    case TrainerOptions::Schedule::kConstant:
      return "constant";
    case TrainerOptions::Schedule::kCyclic:
      return "cyclic";
    case TrainerOptions::Schedule::kPlateau:
      return "plateau";
    case TrainerOptions::Schedule::kCosine:
      return "cosine";
  }
  return "?";
}

// The table of keys: dotted name, setter and getter, in the order ToYaml writes them. `source`
// and `base_dir` travel in a context. The model (a whole model configuration) has no getter here.
struct Context {
  std::string source;
  std::string base_dir;
};

struct Key {
  std::string name;
  std::function<void(const YAML::Node&, ExperimentConfig&, const Context&)> set;
  std::function<YAML::Node(const ExperimentConfig&)> get;
};

const std::vector<Key>& KeyTable() {
  using C = ExperimentConfig;
  using N = YAML::Node;
  using X = Context;
#define SYMFM6D_KEY(name, type, field)                                                 \
  {                                                                                    \
    name, [](const N& v, C& c, const X& x) { c.field = As<type>(v, name, x.source); }, \
        [](const C& c) { return N(c.field); }                                          \
  }
  static const std::vector<Key> table = {
      {"model",
       [](const N& v, C& c, const X& x) {
         if (v.IsScalar()) {
           std::filesystem::path path = v.as<std::string>();
           // Relative paths are relative to the file that names them.
           if (path.is_relative() && !x.base_dir.empty())
             path = std::filesystem::path(x.base_dir) / path;
           c.model = models::LoadModelConfig(path.string());
         } else {
           SYMFM6D_CHECK(v.IsMap(), x.source,
                         ": key 'model' must be a model config path or a mapping");
           YAML::Emitter out;
           out << v;
           c.model = models::ParseModelConfig(out.c_str(), x.source + " (model)");
         }
       },
       nullptr},
      SYMFM6D_KEY("data.dataset", std::string, data.dataset),
      SYMFM6D_KEY("data.format", std::string, data.format),
      SYMFM6D_KEY("data.train_split", std::string, data.train_split),
      SYMFM6D_KEY("data.val_split", std::string, data.val_split),
      SYMFM6D_KEY("data.test_split", std::string, data.test_split),
      SYMFM6D_KEY("data.num_views", int, data.num_views),
      SYMFM6D_KEY("data.max_train_scenes", int, data.max_train_scenes),
      SYMFM6D_KEY("data.max_val_scenes", int, data.max_val_scenes),
      SYMFM6D_KEY("data.workers", int, data.workers),
      SYMFM6D_KEY("data.groups_file", std::string, data.groups_file),
      SYMFM6D_KEY("data.augment", bool, data.augment),
      SYMFM6D_KEY("data.color_jitter", bool, data.augmentation.color_jitter),
      SYMFM6D_KEY("data.rgb_noise", bool, data.augmentation.rgb_noise),
      SYMFM6D_KEY("data.depth_noise_sigma_per_m2", double, data.augmentation.depth_sigma_per_m2),
      SYMFM6D_KEY("data.camera_noise_rotation_deg", double, data.camera_noise.rotation_deg),
      SYMFM6D_KEY("data.camera_noise_translation_m", double, data.camera_noise.translation_m),
      SYMFM6D_KEY("data.min_visib_fract", double, data.min_visib_fract),
      SYMFM6D_KEY("data.points_per_view", int, data.sample.sampling.points_per_view),
      SYMFM6D_KEY("data.min_points", int, data.sample.sampling.min_points),
      SYMFM6D_KEY("data.fill_depth", bool, data.sample.fill_depth),
      SYMFM6D_KEY("data.num_hypotheses", int, data.sample.num_hypotheses),
      SYMFM6D_KEY("data.continuous_steps", int, data.objects.continuous_steps),
      SYMFM6D_KEY("data.num_keypoints", int, data.objects.num_keypoints),
      SYMFM6D_KEY("train.epochs", int, train.epochs),
      SYMFM6D_KEY("train.batch_size", int, train.batch_size),
      SYMFM6D_KEY("train.lr", double, train.lr),
      {"train.schedule",
       [](const N& v, C& c, const X& x) {
         c.train.schedule = ParseSchedule(As<std::string>(v, "train.schedule", x.source), x.source);
       },
       [](const C& c) { return N(std::string(ScheduleName(c.train.schedule))); }},
      SYMFM6D_KEY("train.cyclic_max_lr", double, train.cyclic_max_lr),
      SYMFM6D_KEY("train.cyclic_step_size", int64_t, train.cyclic_step_size),
      SYMFM6D_KEY("train.plateau_factor", double, train.plateau_factor),
      SYMFM6D_KEY("train.plateau_patience", int, train.plateau_patience),
      SYMFM6D_KEY("train.warmup_steps", int64_t, train.warmup_steps),
      SYMFM6D_KEY("train.min_lr", double, train.min_lr),
      SYMFM6D_KEY("train.precise_bn_samples", int, train.precise_bn_samples),
      SYMFM6D_KEY("train.clip_grad_norm", double, train.clip_grad_norm),
      SYMFM6D_KEY("train.max_steps", int64_t, train.max_steps),
      SYMFM6D_KEY("train.init_checkpoint", std::string, init_checkpoint),
      SYMFM6D_KEY("train.threads", int, threads),
      {"train.optimizer",
       [](const N& v, C& c, const X& x) {
         const std::string name = As<std::string>(v, "train.optimizer", x.source);
         SYMFM6D_CHECK(name == "adam" || name == "sgd", x.source,
                       ": train.optimizer must be adam or sgd, got '", name, "'");
         c.train.optimizer =
             name == "sgd" ? TrainerOptions::Optimizer::kSgd : TrainerOptions::Optimizer::kAdam;
       },
       [](const C& c) {
         return N(
             std::string(c.train.optimizer == TrainerOptions::Optimizer::kSgd ? "sgd" : "adam"));
       }},
      SYMFM6D_KEY("train.momentum", double, train.momentum),
      SYMFM6D_KEY("train.sync_bn", bool, train.sync_bn),
      SYMFM6D_KEY("train.bucket_mb", double, train.bucket_mb),
      SYMFM6D_KEY("train.amp", bool, train.amp),
      SYMFM6D_KEY("train.dist_backend", std::string, dist.backend),
      SYMFM6D_KEY("train.dist_timeout_s", double, dist.timeout_s),
      SYMFM6D_KEY("loss.seg_weight", double, train.loss.seg_weight),
      SYMFM6D_KEY("loss.kp_weight", double, train.loss.kp_weight),
      SYMFM6D_KEY("loss.ctr_weight", double, train.loss.ctr_weight),
      SYMFM6D_KEY("loss.focal_gamma", double, train.loss.focal_gamma),
      SYMFM6D_KEY("loss.symmetry_aware", bool, train.loss.symmetry_aware),
      SYMFM6D_KEY("eval.bandwidth_m", double, eval.pose.mean_shift.bandwidth),
      SYMFM6D_KEY("eval.centre_filter", bool, eval.pose.centre_filter),
      SYMFM6D_KEY("eval.centre_filter_factor", double, eval.pose.centre_filter_factor),
      SYMFM6D_KEY("eval.min_points", int, eval.pose.min_points),
      SYMFM6D_KEY("eval.multi_instance", bool, eval.pose.multi_instance),
      SYMFM6D_KEY("eval.icp", bool, eval.icp),
      SYMFM6D_KEY("eval.icp_iterations", int, eval.icp_options.max_iterations),
      SYMFM6D_KEY("eval.icp_max_distance_m", double, eval.icp_options.max_distance_m),
      SYMFM6D_KEY("eval.min_object_points", int, eval.min_object_points),
      SYMFM6D_KEY("eval.max_threshold_m", double, eval.max_threshold_m),
      SYMFM6D_KEY("eval.accuracy_threshold_m", double, eval.accuracy_threshold_m),
      SYMFM6D_KEY("eval.max_samples", int, eval.max_samples),
      SYMFM6D_KEY("eval.overlays", int, eval.overlays),
      SYMFM6D_KEY("eval.matching", std::string, eval.matching),
      {"eval.model_points",
       [](const N& v, C& c, const X& x) {
         c.data.objects.eval_points = data::ParseEvalPoints(
             As<std::string>(v, "eval.model_points", x.source), x.source + ": eval.model_points");
       },
       [](const C& c) { return N(std::string(data::EvalPointsName(c.data.objects.eval_points))); }},
      SYMFM6D_KEY("eval.instances_file", std::string, eval.instances_file),
  };
#undef SYMFM6D_KEY
  return table;
}

YAML::Node ModelNode(const models::ModelConfig& model) {
  const models::ModelOptions& m = model.options;
  YAML::Node node;
  node["model"] = model.model;
  node["n_classes"] = m.n_classes();
  node["n_keypoints"] = m.n_keypoints();
  node["resnet_depth"] = m.resnet_depth();
  node["randla_widths"] = m.randla_widths();
  node["point_features"] = m.point_features();
  node["point_rgb_scale"] = m.point_rgb_scale();
  node["knn"] = m.knn();
  node["sub_sampling"] = m.sub_sampling();
  node["head_width"] = m.head_width();
  node["head_xyz"] = m.head_xyz();
  node["psp_dropout"] = m.psp_dropout();
  node["up_dropout"] = m.up_dropout();
  return node;
}

void SetKey(const std::string& key,
            const YAML::Node& value,
            const Context& context,
            ExperimentConfig& config) {
  if (key.rfind("model.", 0) == 0) {
    // One key of the model: patch the current model configuration and parse it again.
    const std::string leaf = key.substr(6);
    const std::vector<std::string> valid = models::ModelConfigKeys();
    if (std::find(valid.begin(), valid.end(), leaf) == valid.end()) {
      SYMFM6D_THROW(context.source, ": unknown key '", key, "' (did you mean '",
                    core::NearestKey(key, ExperimentConfigKeys()), "'?)");
    }
    YAML::Node node = ModelNode(config.model);
    node[leaf] = value;
    YAML::Emitter out;
    out << node;
    config.model = models::ParseModelConfig(out.c_str(), context.source);
    return;
  }
  const std::vector<Key>& table = KeyTable();
  const auto it =
      std::find_if(table.begin(), table.end(), [&](const Key& entry) { return entry.name == key; });
  if (it == table.end()) {
    SYMFM6D_THROW(context.source, ": unknown key '", key, "' (did you mean '",
                  core::NearestKey(key, ExperimentConfigKeys()), "'?)");
  }
  it->set(value, config, context);
}

}  // namespace

std::string ArchitectureString(const models::ModelConfig& model) {
  const models::ModelOptions& m = model.options;
  std::string widths;
  for (int64_t w : m.randla_widths()) widths += (widths.empty() ? "" : ",") + std::to_string(w);
  return model.model + " n_classes=" + std::to_string(m.n_classes()) +
         " n_keypoints=" + std::to_string(m.n_keypoints()) +
         " resnet_depth=" + std::to_string(m.resnet_depth()) + " randla_widths=" + widths +
         " point_features=" + std::to_string(m.point_features()) +
         " knn=" + std::to_string(m.knn()) + " head_width=" + std::to_string(m.head_width()) +
         (m.head_xyz() ? " head_xyz=true" : "") +
         // Not a parameter shape, but weights trained with one scale are wrong with another.
         (m.point_rgb_scale() != 1.0 ? " point_rgb_scale=" + fmt::format("{}", m.point_rgb_scale())
                                     : std::string());
}

std::vector<std::string> ExperimentConfigKeys() {
  std::vector<std::string> keys;
  for (const Key& key : KeyTable()) keys.push_back(key.name);
  for (const std::string& key : models::ModelConfigKeys()) keys.push_back("model." + key);
  return keys;
}

void ParseExperimentConfig(const std::string& yaml_text,
                           const std::string& source,
                           const std::string& base_dir,
                           ExperimentConfig& config) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    SYMFM6D_THROW(source, ": invalid YAML: ", e.what());
  }
  config.source.push_back(source);
  if (root.IsNull()) return;
  SYMFM6D_CHECK(root.IsMap(), source, ": an experiment configuration must be a YAML mapping");
  const Context context{source, base_dir};
  for (const auto& item : root) {
    const std::string section = As<std::string>(item.first, "(a section name)", source);
    if (section == "model") {
      SetKey("model", item.second, context, config);
      continue;
    }
    if (!item.second.IsMap()) {
      // Either a misplaced key ("lr: ..." at the top) or a section that is not a mapping.
      SetKey(section, item.second, context, config);
      SYMFM6D_THROW(source, ": section '", section, "' must be a mapping");
    }
    for (const auto& entry : item.second) {
      SetKey(section + "." + As<std::string>(entry.first, section + ".(a key name)", source),
             entry.second, context, config);
    }
  }
}

void ApplyOverrides(const std::vector<std::string>& overrides, ExperimentConfig& config) {
  for (const std::string& line : overrides) {
    const size_t eq = line.find('=');
    SYMFM6D_CHECK(eq != std::string::npos && eq > 0, "--set '", line,
                  "': expected section.key=value");
    const std::string key = line.substr(0, eq);
    YAML::Node value;
    try {
      value = YAML::Load(line.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      SYMFM6D_THROW("--set '", line, "': invalid YAML value: ", e.what());
    }
    SetKey(key, value, Context{"--set " + line, ""}, config);
    config.source.push_back("--set " + line);
  }
}

ExperimentConfig LoadExperimentConfig(const std::string& path,
                                      const std::vector<std::string>& overrides) {
  ExperimentConfig config;
  if (!path.empty()) {
    ParseExperimentConfig(ReadText(path, "experiment configuration"), path,
                          std::filesystem::path(path).parent_path().string(), config);
  }
  ApplyOverrides(overrides, config);
  config.Check();
  return config;
}

void ExperimentConfig::Check() const {
  // A check may involve keys from several sources (the file and --set lines): name them all.
  std::string where = source.empty() ? std::string("config") : source.front();
  for (size_t i = 1; i < source.size(); ++i) where += " + " + source[i];
  try {
    io::ParseDatasetFormat(data.format, "data.format");
    SYMFM6D_CHECK(data.num_views >= 1, "data.num_views must be >= 1, got ", data.num_views);
    SYMFM6D_CHECK(data.workers >= 0, "data.workers must be >= 0, got ", data.workers);
    SYMFM6D_CHECK(data.min_visib_fract >= 0 && data.min_visib_fract <= 1,
                  "data.min_visib_fract must be in [0, 1]");
    SYMFM6D_CHECK(threads >= 0, "train.threads must be >= 0");
    SYMFM6D_CHECK(eval.min_object_points >= 1, "eval.min_object_points must be >= 1");
    Matching();  // Throws on an unknown eval.matching.
    SYMFM6D_CHECK(eval.max_threshold_m > 0 && eval.accuracy_threshold_m > 0,
                  "eval thresholds must be > 0");
    SYMFM6D_CHECK(data.objects.num_keypoints == model.options.n_keypoints(), "data.num_keypoints (",
                  data.objects.num_keypoints, ") must equal the model's n_keypoints (",
                  model.options.n_keypoints(), ")");
    SYMFM6D_CHECK(model.model != "ffb6d" || data.num_views == 1,
                  "model: ffb6d takes one view, but data.num_views is ", data.num_views,
                  "; use --set data.num_views=1 or model: symfm6d");
    models::InputContractOf(model.options).Check();
    CheckPointsForViews(data.num_views);
    data.sample.Check();
    data.augmentation.Check();
    data.camera_noise.Check();
    data.objects.Check();
    train.loss.Check();
    eval.pose.Check();
    eval.icp_options.Check();
    SYMFM6D_CHECK(train.epochs >= 1, "train.epochs must be >= 1");
    SYMFM6D_CHECK(train.batch_size >= 1, "train.batch_size must be >= 1");
    SYMFM6D_CHECK(train.lr > 0, "train.lr must be > 0");
    SYMFM6D_CHECK(train.clip_grad_norm >= 0, "train.clip_grad_norm must be >= 0");
    SYMFM6D_CHECK(train.bucket_mb > 0, "train.bucket_mb must be > 0, got ", train.bucket_mb);
    SYMFM6D_CHECK(train.warmup_steps >= 0, "train.warmup_steps must be >= 0");
    SYMFM6D_CHECK(train.min_lr >= 0 && train.min_lr <= train.lr,
                  "train.min_lr must be in [0, train.lr]");
    SYMFM6D_CHECK(train.precise_bn_samples >= 0, "train.precise_bn_samples must be >= 0");
    dist.Check();
    SYMFM6D_CHECK(
        train.schedule != TrainerOptions::Schedule::kCyclic || train.cyclic_max_lr >= train.lr,
        "train.cyclic_max_lr must be >= train.lr");
  } catch (const core::Error& e) {
    SYMFM6D_THROW(where, ": ", e.what());
  }
}

void ExperimentConfig::CheckPointsForViews(int num_views) const {
  // Every layer keeps 1/sub_sampling of each view's points; the last layer needs knn points.
  const models::InputContract contract = models::InputContractOf(model.options);
  const int64_t per_view = data.sample.sampling.points_per_view;
  SYMFM6D_CHECK(
      per_view % contract.PointsPerViewMultiple() == 0, "data.points_per_view = ", per_view,
      " is not a multiple of ", contract.PointsPerViewMultiple(), " (model.sub_sampling ",
      contract.sub_sampling, " to the power of the ", models::InputContract::kLayers,
      " RandLA-Net layers); use --set data.points_per_view=",
      (per_view / contract.PointsPerViewMultiple() + 1) * contract.PointsPerViewMultiple());
  // The pyramid's last layer (cld_xyz3) is searched for knn neighbours.
  const int64_t last = static_cast<int64_t>(num_views) * per_view /
                       (contract.PointsPerViewMultiple() / contract.sub_sampling);
  SYMFM6D_CHECK(last >= model.options.knn(),
                "data.points_per_view = ", data.sample.sampling.points_per_view, " with ",
                num_views, " view(s) leaves ", last,
                " points in the last RandLA-Net layer, fewer than knn = ", model.options.knn(),
                "; use more points per view (--set data.points_per_view=...)");
}

void ExperimentConfig::CheckObjects(const data::ObjectModels& models,
                                    const std::string& dataset) const {
  int max_id = 0;
  for (const auto& [id, object] : models) max_id = std::max(max_id, id);
  SYMFM6D_CHECK(models.empty() || max_id < model.options.n_classes(), dataset,
                "/models: object id ", max_id, " needs model.n_classes >= ", max_id + 1, " (it is ",
                model.options.n_classes(), "): set n_classes: ", max_id + 1,
                " (or more) in the model configuration (the key 'model')");
  for (const auto& [id, object] : models) {
    const int hypotheses = static_cast<int>(object.hypotheses.size());
    SYMFM6D_CHECK(hypotheses <= data.sample.num_hypotheses, dataset, "/models: object ", id, " (",
                  object.name, ") has ", hypotheses, " symmetry hypotheses, more than the ",
                  data.sample.num_hypotheses, " slots of data.num_hypotheses; use --set ",
                  "data.num_hypotheses=", hypotheses, " (or fewer data.continuous_steps)");
  }
}

data::DatasetOptions ExperimentConfig::DatasetOptionsFor(const std::string& split,
                                                         bool training,
                                                         uint64_t seed) const {
  data::DatasetOptions options;
  options.format = io::ParseDatasetFormat(data.format, "data.format");
  options.dataset_dir = data.dataset;
  options.split = split;
  options.num_views = data.num_views;
  options.random_grouping = training && data.num_views > 1;
  options.groups_file = training ? "" : data.groups_file;
  options.max_scenes = training ? data.max_train_scenes : data.max_val_scenes;
  options.sample = data.sample;
  options.contract = models::InputContractOf(model.options);
  data::ApplyInputContract(options.contract, options.sample);
  options.augment = training && data.augment;
  options.augmentation = data.augmentation;
  options.camera_noise = data.camera_noise;
  options.min_visib_fract = data.min_visib_fract;
  options.seed = seed;
  return options;
}

eval::Matching ExperimentConfig::Matching() const {
  if (eval.matching == "auto") {
    return io::ParseDatasetFormat(data.format, "data.format") == io::DatasetFormat::kYcbv
               ? eval::Matching::kYcbVideo
               : eval::Matching::kBop;
  }
  return eval::ParseMatching(eval.matching, "eval.matching");
}

std::string ExperimentConfig::ToYaml() const {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "model" << YAML::Value << ModelNode(model);
  // Every other key of the table, "section.name" as a mapping per section.
  std::string section;
  std::set<std::string> written;
  for (const Key& key : KeyTable()) {
    if (!key.get) continue;
    const size_t dot = key.name.find('.');
    const std::string this_section = key.name.substr(0, dot);
    if (this_section != section) {
      SYMFM6D_CHECK(written.insert(this_section).second, "ToYaml: the keys of section '",
                    this_section, "' are not together in the key table");
      if (!section.empty()) out << YAML::EndMap;
      section = this_section;
      out << YAML::Key << section << YAML::Value << YAML::BeginMap;
    }
    out << YAML::Key << key.name.substr(dot + 1) << YAML::Value << key.get(*this);
  }
  if (!section.empty()) out << YAML::EndMap;
  out << YAML::EndMap;
  return std::string("# Resolved experiment configuration (symfm6d::engine::ExperimentConfig)\n") +
         out.c_str() + "\n";
}

}  // namespace symfm6d::engine
