// Processes training together through LibTorch's c10d: rendezvous on a c10d TCPStore with
// torchrun's environment conventions, and collectives on ProcessGroupGloo (CPU tensors) or,
// in CUDA builds that have it, ProcessGroupNCCL (CUDA tensors).
//
// Environment (as torchrun sets it; a cluster scheduler or `symfm6d_train --nproc N` may too):
//   WORLD_SIZE   number of processes (absent or 1: no process group is needed)
//   RANK         this process, 0 .. WORLD_SIZE−1 (rank 0 hosts the store)
//   LOCAL_RANK   this process on its machine (picks cuda:LOCAL_RANK); LOCAL_WORLD_SIZE
//   MASTER_ADDR  host of rank 0 (default 127.0.0.1); MASTER_PORT its store port (default 29500)
//   TORCHELASTIC_USE_AGENT_STORE=True  the launcher hosts the store (torchrun ≥ 2.x)
//   GLOO_SOCKET_IFNAME  network interface for Gloo (otherwise the address MASTER_ADDR routes from)
//
// Every collective is blocking unless it returns a Work, and throws a core::Error naming the
// operation, this rank and the likely cause when another process died or stopped answering
// (Gloo notices a closed connection at once; a silent peer after the timeout).
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace symfm6d::distributed {

/// torchrun's variables, parsed and checked.
struct LaunchEnv {
  bool distributed = false;  ///< WORLD_SIZE was set.
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  int local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  bool agent_store = false;   ///< TORCHELASTIC_USE_AGENT_STORE=True.
  std::string socket_ifname;  ///< GLOO_SOCKET_IFNAME.
  void Check() const;
};

/// Parses the variables through `getenv` (tests pass a map); throws naming the variable when a
/// value is not a number or is out of range (RANK ≥ WORLD_SIZE, a port outside 1..65535, RANK
/// without WORLD_SIZE, ...).
LaunchEnv ParseLaunchEnv(const std::function<const char*(const char*)>& getenv);
/// ParseLaunchEnv(std::getenv).
LaunchEnv ReadLaunchEnv();

struct GroupOptions {
  std::string backend = "auto";  ///< gloo, nccl, or auto (nccl for CUDA devices when built in).
  double timeout_s = 1800;       ///< Rendezvous and every collective (torch's default: 30 min).
  int gloo_threads = 2;          ///< Gloo's worker threads per group.
  void Check() const;
};

/// The backends this build has, e.g. "gloo" or "gloo, nccl".
std::string AvailableBackends();

/// An asynchronous collective in flight.
class Work {
 public:
  Work() = default;
  explicit Work(std::function<void()> wait) : wait_(std::move(wait)) {}
  /// Blocks until done; throws core::Error on failure. A no-op when already waited.
  void Wait();
  bool pending() const { return static_cast<bool>(wait_); }

 private:
  std::function<void()> wait_;
};

class ProcessGroup {
 public:
  /// Joins the other WORLD_SIZE − 1 processes: rank 0 starts the TCPStore at MASTER_ADDR:
  /// MASTER_PORT (unless the launcher hosts it), everyone connects, and the first group
  /// ("default") is created. Blocks until all have arrived or the timeout passes.
  static std::shared_ptr<ProcessGroup> Connect(const LaunchEnv& env,
                                               const GroupOptions& options,
                                               const torch::Device& device);
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  /// Another group of the same processes (its own connections and order of operations), e.g.
  /// one for gradients and one for batch-norm statistics. Every rank must call it, in the same
  /// order, with the same name.
  std::shared_ptr<ProcessGroup> NewGroup(const std::string& name);

  int rank() const { return rank_; }
  int world_size() const { return world_size_; }
  const std::string& backend() const { return backend_; }
  const torch::Device& device() const { return device_; }
  double timeout_s() const { return options_.timeout_s; }

  /// Sum (or max) of `tensor` over every process, in place. `tensor` is contiguous, on the
  /// group's device.
  void AllReduce(torch::Tensor& tensor, bool max = false);
  Work AllReduceAsync(torch::Tensor tensor, const std::string& what);
  /// Copies `root`'s values into `tensor` on every process.
  void Broadcast(torch::Tensor& tensor, int root = 0);
  /// Broadcasts the values of every tensor (flattened into one buffer per dtype).
  void BroadcastAll(const std::vector<torch::Tensor>& tensors, int root = 0);
  /// `root`'s text on every process.
  void BroadcastString(std::string* text, int root = 0);
  void Barrier();
  /// Every rank says whether its set-up went well; throws on the ranks that did when another did
  /// not ("rank 1 of 2 failed to start: see its error"), so none waits for a peer that is gone.
  void AgreeOrThrow(bool ok, const std::string& what);

  /// Marks the group failed: its destructor then leaves c10d's objects alone (their threads
  /// may be blocked on a dead peer), so that the process can exit with its error.
  void Abandon() { abandoned_ = true; }

  struct Impl;

 private:
  ProcessGroup() = default;
  [[noreturn]] void Fail(const std::string& what, const std::exception& e);
  std::unique_ptr<Impl> impl_;
  int rank_ = 0, world_size_ = 1;
  std::string backend_;
  torch::Device device_{torch::kCPU};
  GroupOptions options_;
  bool abandoned_ = false;
};

/// The message of an exception without the C++ backtrace c10::Error appends.
std::string ShortMessage(const std::exception& e);

}  // namespace symfm6d::distributed
