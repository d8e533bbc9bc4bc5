// symfm6d_train: trains FFB6D / SyMFM6D on a BOP dataset.
//
//   symfm6d_train --config configs/train/default.yaml --run-dir runs/NAME
//       [--set section.key=value ...] [--resume] [--threads N] [--seed S] [--device cpu|cuda]
//   symfm6d_train --plot RUN_DIR        (redraw RUN_DIR/curves.png from metrics.jsonl)
//   symfm6d_train --nproc N ...         (data-parallel: N processes on this machine)
//   torchrun --nproc-per-node N --no-python symfm6d_train ...   (or RANK, WORLD_SIZE,
//       MASTER_ADDR, MASTER_PORT, LOCAL_RANK set by a scheduler: one process per rank)
//
// The run directory receives config.yaml (the resolved configuration), train.log, metrics.jsonl
// (one JSON line per step and per validation), last.pt and best.pt (atomic checkpoints),
// curves.png and summary.json.
#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/random.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/data/frame_source.h"
#include "symfm6d/distributed/launch.h"
#include "symfm6d/distributed/process_group.h"
#include "symfm6d/engine/checkpoint.h"
#include "symfm6d/engine/data_source.h"
#include "symfm6d/engine/evaluator.h"
#include "symfm6d/engine/experiment.h"
#include "symfm6d/engine/visualize.h"
#include "symfm6d/tensor/tensor.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

namespace fs = std::filesystem;

struct TrainFlags {
  std::string config;
  std::string run_dir;
  std::vector<std::string> overrides;
  bool resume = false;
  std::string plot;
  bool no_progress = false;
  bool check_config = false;
  int nproc = 0;
};

// A worker failed; the launcher has said which and how.
struct LauncherFailed {};

// argv without --nproc and its value (what every launched worker gets).
std::vector<std::string> WorkerArgs(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--nproc") {
      ++i;
      continue;
    }
    if (a.rfind("--nproc=", 0) == 0) continue;
    args.push_back(a);
  }
  return args;
}

void RunTrain(const CommonFlags& common, const TrainFlags& flags, int argc, char** argv) {
  core::SetLogLevel(core::ParseLogLevel(common.log_level));
  if (flags.check_config) {
    // Every check that needs no dataset: keys, types, ranges, the input contract, views.
    engine::LoadExperimentConfig(flags.config, flags.overrides);
    std::printf("%s: the configuration is valid\n", flags.config.c_str());
    return;
  }
  if (flags.nproc > 0) {
    // The launcher: N workers of this program with torchrun's environment.
    SYMFM6D_CHECK(std::getenv("WORLD_SIZE") == nullptr,
                  "--nproc starts workers itself; WORLD_SIZE is already set (this process is a "
                  "worker of torchrun or a scheduler): drop --nproc");
    SYMFM6D_CHECK(flags.plot.empty(), "--nproc and --plot do not go together");
    distributed::LaunchOptions launch;
    launch.nproc = flags.nproc;
    const int code =
        distributed::LaunchLocal(distributed::SelfExecutable(), WorkerArgs(argc, argv), launch);
    if (code != 0) throw LauncherFailed();
    return;
  }
  if (!flags.plot.empty()) {
    std::printf("%s\n", engine::WriteTrainingCurves(flags.plot).c_str());
    return;
  }
  SYMFM6D_CHECK(!flags.run_dir.empty(), "--run-dir is required");
  engine::ExperimentConfig config = engine::LoadExperimentConfig(flags.config, flags.overrides);
  SYMFM6D_CHECK(!config.data.dataset.empty(),
                "data.dataset is not set (in the config or with --set data.dataset=DIR)");
  const distributed::LaunchEnv env = distributed::ReadLaunchEnv();
  const bool lead = env.rank == 0;
  // Rank 0 alone logs what a user follows; the others keep warnings and errors.
  if (!lead && core::ParseLogLevel(common.log_level) == core::LogLevel::kInfo)
    core::SetLogLevel(core::LogLevel::kWarning);
  std::string device_name = common.device;
  // One GPU per process on a machine: plain "cuda" means cuda:LOCAL_RANK.
  if (env.distributed && device_name == "cuda")
    device_name = "cuda:" + std::to_string(env.local_rank);
  const torch::Device device = tensor::ParseDevice(device_name);
  int threads = config.threads;
  if (threads == 0 && env.local_world_size > 1) {
    // As torchrun's OMP_NUM_THREADS advice: share the cores among this machine's processes.
    threads =
        std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / env.local_world_size);
  }
  if (threads > 0) torch::set_num_threads(threads);
  tensor::SeedEverything(common.seed);
  // Dropout masks differ between ranks (their samples do too); rank 0 keeps the seed's.
  if (env.rank > 0) torch::manual_seed(core::DeriveSeed(common.seed, env.rank));
  std::shared_ptr<distributed::ProcessGroup> group;
  if (env.distributed && env.world_size > 1) {
    group = distributed::ProcessGroup::Connect(env, config.dist, device);
  }

  // Set-up: every rank reads the data; should one fail, the others stop too instead of waiting.
  const fs::path run(flags.run_dir);
  bool setup_ok = false;
  core::Timer timer;
  data::ObjectModels object_models;
  std::shared_ptr<const data::MultiViewDataset> train_set, val_set;
  models::PoseNet model{nullptr};
  try {
    // The run directory: refuse to mix two runs unless resuming.
    if (lead && !flags.resume && fs::exists(run / "last.pt")) {
      SYMFM6D_THROW(flags.run_dir,
                    " already holds a run (last.pt); use --resume to continue it or another "
                    "--run-dir");
    }

    object_models =
        data::LoadObjectModels(io::ParseDatasetFormat(config.data.format, "data.format"),
                               config.data.dataset, config.data.objects);
    config.CheckObjects(object_models, config.data.dataset);
    train_set = std::make_shared<const data::MultiViewDataset>(
        config.DatasetOptionsFor(config.data.train_split, true, common.seed), object_models);
    if (data::SplitExists(io::ParseDatasetFormat(config.data.format, "data.format"),
                          config.data.dataset, config.data.val_split)) {
      val_set = std::make_shared<const data::MultiViewDataset>(
          config.DatasetOptionsFor(config.data.val_split, false, common.seed), object_models);
    } else {
      SYMFM6D_LOG_WARNING(
          "no '{}' split in {}: training without validation (best.pt is not "
          "written)",
          config.data.val_split, config.data.dataset);
    }
    SYMFM6D_LOG_INFO("{} objects, {} training samples, {} validation samples ({:.1f} s)",
                     object_models.size(), train_set->size(), val_set ? val_set->size() : 0,
                     timer.ElapsedSeconds());

    model = models::CreateModel(config.model.model, config.model.options);
    if (lead && !config.init_checkpoint.empty() && !flags.resume) {
      // Weights only; the architecture may differ in name (a single-view FFB6D run starting a
      // multi-view one) but every tensor must match in shape. Other ranks get them from rank 0.
      engine::LoadCheckpoint(config.init_checkpoint, *model, nullptr, nullptr, "");
    }
    // Everything is readable: only now the run directory is created (a failed start leaves none).
    if (lead) {
      fs::create_directories(run);
      core::AddLogFile((run / "train.log").string());
      WriteFileAtomic((run / "config.yaml").string(), config.ToYaml());
      if (val_set) data::WriteViewGroups((run / "val_groups.json").string(), val_set->Groups(0));
    }
    SYMFM6D_LOG_INFO("run {}: {} (config {})", flags.run_dir,
                     engine::ArchitectureString(config.model),
                     flags.config.empty() ? "defaults" : flags.config);
    if (lead && !config.init_checkpoint.empty() && !flags.resume)
      SYMFM6D_LOG_INFO("initialised from {}", config.init_checkpoint);

    model->to(device);
    setup_ok = true;
  } catch (...) {
    if (group) group->AgreeOrThrow(false, "to start");
    throw;
  }
  if (group) group->AgreeOrThrow(setup_ok, "to start");

  engine::TrainerOptions options = config.train;
  options.run_dir = flags.run_dir;
  options.architecture = engine::ArchitectureString(config.model);
  options.resume = flags.resume;
  options.progress = !flags.no_progress;
  options.group = group;
  data::LoaderOptions loader;
  loader.workers = config.data.workers;
  loader.seed = common.seed;
  engine::DatasetSource source(train_set, loader);

  engine::ValidateFn validate;
  if (val_set) {
    validate = [&](models::PoseNet& net) {
      engine::EvaluateOptions eval_options;
      eval_options.config = config.eval;
      eval_options.matching = config.Matching();
      eval_options.loss = config.train.loss;
      eval_options.device = device;
      eval_options.workers = config.data.workers;
      eval_options.progress = !flags.no_progress;
      eval_options.label = "validate";
      const engine::EvaluationResult r = engine::Evaluate(net, val_set, eval_options);
      SYMFM6D_LOG_INFO(
          "validation: loss {:.4f}, ADD-S AUC {:.2f}, ADD(-S) AUC {:.2f} over {} "
          "objects",
          r.mean_loss, r.summary.all.adds_auc, r.summary.all.add_or_adds_auc, r.instances.size());
      return std::make_pair(r.mean_loss, r.summary.all.adds_auc);
    };
  }
  engine::TrainReport report;
  const std::vector<engine::EpochSummary> epochs =
      engine::Train(model, source, options, validate, &report);
  if (!lead) return;  // Rank 0 writes the run's files.
  const std::string curves = engine::WriteTrainingCurves(flags.run_dir);

  nlohmann::json summary = {{"architecture", options.architecture},
                            {"train_samples", train_set->size()},
                            {"val_samples", val_set ? val_set->size() : 0},
                            {"seconds", timer.ElapsedSeconds()},
                            {"skipped_samples", source.skipped()},
                            {"peak_rss_mib", PeakRssMiB()},
                            {"throughput",
                             {{"steps", report.steps},
                              {"step_seconds", report.step_seconds},
                              {"samples_per_s", report.samples_per_s}}},
                            {"distributed",
                             {{"world_size", report.world_size},
                              {"backend", group ? group->backend() : std::string("none")},
                              {"threads_per_process", torch::get_num_threads()},
                              {"sync_bn_layers", report.sync_bn_layers},
                              {"gradient_buckets", report.buckets},
                              {"gradient_mib", report.gradient_mib},
                              {"allreduce_ms", report.allreduce_ms},
                              {"allreduce_wait_ms_per_step", report.allreduce_wait_ms},
                              {"replica_max_abs_diff", report.replica_max_abs_diff}}},
                            {"epochs", nlohmann::json::array()}};
  for (const engine::EpochSummary& e : epochs) {
    summary["epochs"].push_back({{"epoch", e.epoch + 1},
                                 {"train_loss", e.train_loss},
                                 {"validation_loss", e.validation_loss},
                                 {"validation_adds_auc", e.validation_metric},
                                 {"skipped", e.skipped}});
  }
  WriteFileAtomic((run / "summary.json").string(), summary.dump(2) + "\n");
  std::printf("trained %zu epoch(s) in %s; checkpoints in %s, curves %s\n", epochs.size(),
              core::FormatDuration(timer.ElapsedSeconds()).c_str(), flags.run_dir.c_str(),
              curves.c_str());
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_train: train FFB6D / SyMFM6D on a BOP dataset");
  CommonFlags common;
  TrainFlags flags;
  common.Add(&app);
  app.add_option("--config", flags.config, "experiment YAML (configs/train/*.yaml)");
  app.add_option("--run-dir", flags.run_dir, "run directory (config, log, metrics, checkpoints)");
  app.add_option("--set", flags.overrides, "override a config key: section.key=value")->take_all();
  app.add_flag("--resume", flags.resume, "continue the run in --run-dir from last.pt");
  app.add_option("--plot", flags.plot, "only redraw RUN_DIR/curves.png and exit");
  app.add_flag("--no-progress", flags.no_progress, "no progress bars (log lines only)");
  app.add_flag("--check-config", flags.check_config,
               "only load and check --config with --set (no dataset needed), then exit");
  app.add_option("--nproc", flags.nproc,
                 "data-parallel training in N local processes (c10d Gloo on CPU, NCCL on CUDA; "
                 "torchrun or RANK/WORLD_SIZE/MASTER_ADDR/MASTER_PORT work as well)")
      ->check(CLI::Range(1, 1024));
  try {
    return RunApp(&app, argc, argv, [&] { RunTrain(common, flags, argc, argv); });
  } catch (const LauncherFailed&) {
    return 1;
  }
}
