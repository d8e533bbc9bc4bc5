#include "symfm6d/distributed/launch.h"

#include "symfm6d/core/check.h"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

namespace symfm6d::distributed {
namespace {

std::vector<pid_t> g_workers;

void ForwardSignal(int signal) {
  for (pid_t pid : g_workers) {
    if (pid > 0) kill(pid, signal);
  }
}

std::string Describe(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    return "was killed by signal " + std::to_string(s) + " (" + strsignal(s) + ")";
  }
  return "stopped (status " + std::to_string(status) + ")";
}

}  // namespace

void LaunchOptions::Check() const {
  SYMFM6D_CHECK(nproc >= 1 && nproc <= 1024, "--nproc must be in 1..1024, got ", nproc);
  SYMFM6D_CHECK(grace_s >= 0, "launcher grace period must be >= 0");
}

int FreeLocalPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  SYMFM6D_CHECK(fd >= 0, "cannot open a socket to find a free port: ", std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
                  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0;
  const int error = errno;
  close(fd);
  SYMFM6D_CHECK(ok, "cannot find a free port on 127.0.0.1: ", std::strerror(error));
  return ntohs(addr.sin_port);
}

std::string SelfExecutable() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

int LaunchLocal(const std::string& program,
                const std::vector<std::string>& args,
                const LaunchOptions& options) {
  options.Check();
  const char* env_port = std::getenv("MASTER_PORT");
  const std::string port = env_port != nullptr ? env_port : std::to_string(FreeLocalPort());
  std::fflush(stdout);
  std::fflush(stderr);
  g_workers.assign(static_cast<size_t>(options.nproc), -1);
  for (int rank = 0; rank < options.nproc; ++rank) {
    const pid_t pid = fork();
    SYMFM6D_CHECK(pid >= 0, "cannot start worker ", rank, ": ", std::strerror(errno));
    if (pid == 0) {
      const std::string n = std::to_string(options.nproc), r = std::to_string(rank);
      setenv("MASTER_ADDR", "127.0.0.1", 1);
      setenv("MASTER_PORT", port.c_str(), 1);
      setenv("WORLD_SIZE", n.c_str(), 1);
      setenv("LOCAL_WORLD_SIZE", n.c_str(), 1);
      setenv("RANK", r.c_str(), 1);
      setenv("LOCAL_RANK", r.c_str(), 1);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(program.c_str()));
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(program.c_str(), argv.data());
      std::fprintf(stderr, "error: cannot run %s: %s\n", program.c_str(), std::strerror(errno));
      _exit(127);
    }
    g_workers[static_cast<size_t>(rank)] = pid;
  }
  struct sigaction forward {};
  forward.sa_handler = ForwardSignal;
  sigemptyset(&forward.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &forward, &old_int);
  sigaction(SIGTERM, &forward, &old_term);

  int running = options.nproc;
  int exit_code = 0;
  bool stopping = false;
  std::chrono::steady_clock::time_point stop_time;
  while (running > 0) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, stopping ? WNOHANG : 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (pid == 0) {
      // Stopping after a failure: escalate once the grace period is over.
      const double waited =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - stop_time).count();
      if (waited > options.grace_s) {
        ForwardSignal(SIGKILL);
        stopping = false;  // Now block until they are gone.
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      continue;
    }
    int rank = -1;
    for (size_t i = 0; i < g_workers.size(); ++i) {
      if (g_workers[i] == pid) rank = static_cast<int>(i);
    }
    if (rank < 0) continue;
    g_workers[static_cast<size_t>(rank)] = -1;
    --running;
    const bool failed = !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    if (failed && exit_code == 0) {
      exit_code = 1;
      std::fprintf(stderr, "error: rank %d of %d %s; stopping the other %d worker(s)\n", rank,
                   options.nproc, Describe(status).c_str(), running);
      if (running > 0) {
        ForwardSignal(SIGTERM);
        stopping = true;
        stop_time = std::chrono::steady_clock::now();
      }
    }
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  g_workers.clear();
  return exit_code;
}

}  // namespace symfm6d::distributed
