// Data-parallel training as users run it, on loopback: a rank killed in the middle of training,
// directly (ranks started with torchrun's variables, as a scheduler does) and under the --nproc
// launcher.
#include "symfm6d/distributed/launch.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "tests/apps/app_test_util.h"
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;
using symfm6d::apps::testing_util::FreshDir;
using symfm6d::apps::testing_util::RunApp;
using symfm6d::apps::testing_util::RunResult;
using Clock = std::chrono::steady_clock;

const std::string kSource = SYMFM6D_SOURCE_DIR;

// Four generated scenes of three views: four training samples, two steps of a global batch of 2.
const fs::path& Data() {
  static const fs::path data = [] {
    // Per process: ctest runs this file's tests in parallel, each regenerating its data.
    const fs::path dir =
        FreshDir("symfm6d_distributed_data_" + std::to_string(getpid()), true) / "data";
    const RunResult r = RunApp("symfm6d_generate", "--config " + kSource +
                                                       "/configs/generate/main.yaml --objects "
                                                       "2,13,19 --objects-min 2 --objects-max 3 "
                                                       "--threads 1 --scenes 4 --split train "
                                                       "--out " +
                                                       dir.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return dir;
  }();
  return data;
}

// The CPU configuration, small inputs, no dropout (its masks depend on the process), one thread
// per process, synchronised batch norm: one process with batch 2 and two with batch 1 compute the
// same gradients up to rounding. SGD, because Adam's first steps are about lr·sign(g): rounding
// in gradients that are nearly zero becomes a difference of 2·lr there (measured: 0.7 % of the
// weights after one step), while SGD keeps differences as small as the gradients'.
std::string Train(const std::string& extra) {
  return "--config " + kSource +
         "/configs/train/main.yaml --no-progress --set data.dataset=" + Data().string() +
         " data.points_per_view=512 data.min_points=50 data.workers=0 train.threads=1"
         " model.psp_dropout=0 model.up_dropout=0 train.schedule=constant train.optimizer=sgd "
         "train.lr=0.02"
         " train.sync_bn=true train.dist_timeout_s=60 " +
         extra;
}

// A child process running `app` with `args` and extra environment; output into `log`.
pid_t Spawn(const std::string& app,
            const std::vector<std::string>& args,
            const std::vector<std::pair<std::string, std::string>>& env,
            const fs::path& log) {
  const std::string program = std::string(SYMFM6D_APPS_DIR) + "/" + app;
  const pid_t pid = fork();
  if (pid == 0) {
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv{const_cast<char*>(program.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(program.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

std::vector<std::string> Split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::string ReadText(const fs::path& path) {
  std::ifstream file(path);
  return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

// Waits until rank 0 has written a training step to metrics.jsonl (true) or `limit_s` passed.
bool TrainingStarted(const fs::path& run, double limit_s) {
  const auto start = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - start).count() < limit_s) {
    if (ReadText(run / "metrics.jsonl").find("\"loss\"") != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return false;
}

// Waits for `pid` up to `limit_s`; returns its status and the seconds it took (−1: still running,
// then it is killed).
std::pair<int, double> WaitFor(pid_t pid, double limit_s) {
  const auto start = Clock::now();
  int status = 0;
  while (true) {
    const double waited = std::chrono::duration<double>(Clock::now() - start).count();
    if (waitpid(pid, &status, WNOHANG) == pid) return {status, waited};
    if (waited > limit_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return {status, -1.0};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

// Many epochs: the run is killed long before it ends.
std::string LongRun(const fs::path& run) {
  return Train("train.batch_size=1 train.epochs=1000 --run-dir " + run.string());
}

TEST(Distributed, AKilledRankMakesTheOtherStopWithAClearErrorInsteadOfHanging) {
  const fs::path root = FreshDir("symfm6d_distributed_kill", true);
  const fs::path run = root / "run";
  const std::string port = std::to_string(symfm6d::distributed::FreeLocalPort());
  // Two ranks started as a scheduler would: the variables, one process each.
  std::vector<pid_t> ranks;
  for (int rank = 0; rank < 2; ++rank) {
    ranks.push_back(Spawn("symfm6d_train", Split(LongRun(run)),
                          {{"MASTER_ADDR", "127.0.0.1"},
                           {"MASTER_PORT", port},
                           {"WORLD_SIZE", "2"},
                           {"RANK", std::to_string(rank)}},
                          root / ("rank" + std::to_string(rank) + ".log")));
  }
  const bool started = TrainingStarted(run, 120);
  kill(ranks[1], SIGKILL);
  waitpid(ranks[1], nullptr, 0);
  const auto [status, seconds] = WaitFor(ranks[0], 60);
  const std::string output = ReadText(root / "rank0.log");
  ASSERT_TRUE(started) << output;
  ASSERT_GE(seconds, 0.0) << "rank 0 still ran 60 s after rank 1 was killed\n" << output;
  EXPECT_LT(seconds, 30.0);  // Gloo sees the closed connection at once; the timeout is 60 s.
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 1) << output;
  EXPECT_NE(output.find("error: distributed (gloo): "), std::string::npos) << output;
  EXPECT_NE(output.find("failed on rank 0 of 2"), std::string::npos) << output;
  EXPECT_NE(output.find("Another process has probably exited"), std::string::npos) << output;
  // One error line, without a C++ backtrace.
  EXPECT_EQ(output.find("frame #"), std::string::npos) << output;
  std::printf("rank 0 stopped %.2f s after rank 1 was killed\n", seconds);
}

TEST(Distributed, TheLauncherStopsTheOtherWorkersWhenOneDies) {
  const fs::path root = FreshDir("symfm6d_distributed_launcher", true);
  const fs::path run = root / "run";
  std::vector<std::string> args = Split(LongRun(run));
  args.push_back("--nproc");
  args.push_back("2");
  const pid_t launcher = Spawn("symfm6d_train", args, {}, root / "launcher.log");
  const bool started = TrainingStarted(run, 120);
  // The workers are the launcher's children, rank 0 first.
  const std::string children = ReadText("/proc/" + std::to_string(launcher) + "/task/" +
                                        std::to_string(launcher) + "/children");
  const std::vector<std::string> workers = Split(children);
  ASSERT_EQ(workers.size(), 2u) << children;
  kill(std::stoi(workers[1]), SIGKILL);
  const auto [status, seconds] = WaitFor(launcher, 60);
  const std::string output = ReadText(root / "launcher.log");
  ASSERT_TRUE(started) << output;
  ASSERT_GE(seconds, 0.0) << "the launcher still ran 60 s after rank 1 was killed\n" << output;
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 1) << output;
  EXPECT_NE(output.find("error: rank 1 of 2 was killed by signal 9"), std::string::npos) << output;
  EXPECT_EQ(kill(std::stoi(workers[0]), 0), -1) << "rank 0 outlived the launcher";
  std::printf("the launcher stopped %.2f s after rank 1 was killed\n", seconds);
}

}  // namespace
