#include "symfm6d/distributed/process_group.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"

#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/version.h>
#ifdef SYMFM6D_HAVE_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif
#ifdef SYMFM6D_HAVE_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <c10/util/Exception.h>

#include <cstdlib>
#include <exception>
#include <map>

namespace symfm6d::distributed {
namespace {

// LibTorch 2.x puts the collectives of a backend on c10d::Backend; 1.13 on ProcessGroup.
#if TORCH_VERSION_MAJOR >= 2
using BackendBase = c10d::Backend;
#else
using BackendBase = c10d::ProcessGroup;
#endif

int ParseInt(const char* name, const char* value, int lo, int hi) {
  std::string text(value);
  size_t used = 0;
  long parsed = 0;
  try {
    parsed = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  SYMFM6D_CHECK(used == text.size() && !text.empty(), "environment variable ", name, "='", text,
                "' is not an integer");
  SYMFM6D_CHECK(parsed >= lo && parsed <= hi, "environment variable ", name, "=", parsed,
                " is outside ", lo, "..", hi);
  return static_cast<int>(parsed);
}

bool IsLoopback(const std::string& host) {
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

std::chrono::milliseconds Milliseconds(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0));
}

}  // namespace

std::string ShortMessage(const std::exception& e) {
  if (const auto* c10 = dynamic_cast<const c10::Error*>(&e)) return c10->what_without_backtrace();
  return e.what();
}

void LaunchEnv::Check() const {
  SYMFM6D_CHECK(world_size >= 1, "WORLD_SIZE must be >= 1, got ", world_size);
  SYMFM6D_CHECK(rank >= 0 && rank < world_size,
                "RANK must be in 0..WORLD_SIZE-1 = ", world_size - 1, ", got ", rank);
  SYMFM6D_CHECK(local_world_size >= 1 && local_world_size <= world_size,
                "LOCAL_WORLD_SIZE must be in 1..WORLD_SIZE, got ", local_world_size);
  SYMFM6D_CHECK(local_rank >= 0 && local_rank < local_world_size,
                "LOCAL_RANK must be in 0..LOCAL_WORLD_SIZE-1 = ", local_world_size - 1, ", got ",
                local_rank);
  SYMFM6D_CHECK(master_port >= 1 && master_port <= 65535, "MASTER_PORT must be in 1..65535");
  SYMFM6D_CHECK(!master_addr.empty(), "MASTER_ADDR must not be empty");
}

LaunchEnv ParseLaunchEnv(const std::function<const char*(const char*)>& getenv) {
  LaunchEnv env;
  const char* world = getenv("WORLD_SIZE");
  const char* rank = getenv("RANK");
  if (world == nullptr) {
    SYMFM6D_CHECK(rank == nullptr, "RANK is set (", rank,
                  ") but WORLD_SIZE is not: set both (torchrun does) or neither");
    return env;
  }
  env.distributed = true;
  env.world_size = ParseInt("WORLD_SIZE", world, 1, 1 << 20);
  SYMFM6D_CHECK(rank != nullptr, "WORLD_SIZE is set (", world,
                ") but RANK is not: every process needs its RANK");
  env.rank = ParseInt("RANK", rank, 0, env.world_size - 1);
  const char* local_world = getenv("LOCAL_WORLD_SIZE");
  env.local_world_size = local_world != nullptr
                             ? ParseInt("LOCAL_WORLD_SIZE", local_world, 1, env.world_size)
                             : env.world_size;
  const char* local_rank = getenv("LOCAL_RANK");
  env.local_rank = local_rank != nullptr
                       ? ParseInt("LOCAL_RANK", local_rank, 0, env.local_world_size - 1)
                       : env.rank % env.local_world_size;
  if (const char* addr = getenv("MASTER_ADDR")) env.master_addr = addr;
  if (const char* port = getenv("MASTER_PORT"))
    env.master_port = ParseInt("MASTER_PORT", port, 1, 65535);
  if (const char* agent = getenv("TORCHELASTIC_USE_AGENT_STORE"))
    env.agent_store = std::string(agent) == "True" || std::string(agent) == "1";
  if (const char* ifname = getenv("GLOO_SOCKET_IFNAME")) env.socket_ifname = ifname;
  env.Check();
  return env;
}

LaunchEnv ReadLaunchEnv() {
  return ParseLaunchEnv([](const char* name) { return std::getenv(name); });
}

void GroupOptions::Check() const {
  SYMFM6D_CHECK(backend == "auto" || backend == "gloo" || backend == "nccl",
                "train.dist_backend must be auto, gloo or nccl, got '", backend, "'");
  SYMFM6D_CHECK(timeout_s > 0, "train.dist_timeout_s must be > 0, got ", timeout_s);
  SYMFM6D_CHECK(gloo_threads >= 1, "Gloo threads must be >= 1, got ", gloo_threads);
}

std::string AvailableBackends() {
  std::string list;
#ifdef SYMFM6D_HAVE_GLOO
  list += "gloo";
#endif
#ifdef SYMFM6D_HAVE_NCCL
  list += list.empty() ? "nccl" : ", nccl";
#endif
  return list.empty() ? "none" : list;
}

void Work::Wait() {
  if (!wait_) return;
  std::function<void()> wait = std::move(wait_);
  wait_ = nullptr;
  wait();
}

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<BackendBase> pg;
  std::map<std::string, int> groups;  // Names used by NewGroup (each once).
};

namespace {

c10::intrusive_ptr<BackendBase> CreateBackend(const std::string& backend,
                                              const c10::intrusive_ptr<c10d::Store>& store,
                                              const LaunchEnv& env,
                                              const GroupOptions& options) {
#ifdef SYMFM6D_HAVE_NCCL
  if (backend == "nccl") {
    auto nccl_options = c10d::ProcessGroupNCCL::Options::create();
    nccl_options->timeout = Milliseconds(options.timeout_s);
    return c10::make_intrusive<c10d::ProcessGroupNCCL>(store, env.rank, env.world_size,
                                                       nccl_options);
  }
#endif
#ifdef SYMFM6D_HAVE_GLOO
  if (backend == "gloo") {
    auto gloo_options = c10d::ProcessGroupGloo::Options::create(Milliseconds(options.timeout_s));
    if (!env.socket_ifname.empty()) {
      gloo_options->devices.push_back(
          c10d::ProcessGroupGloo::createDeviceForInterface(env.socket_ifname));
    } else if (IsLoopback(env.master_addr)) {
      gloo_options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    } else {
      gloo_options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    }
    gloo_options->threads = options.gloo_threads;
    return c10::make_intrusive<c10d::ProcessGroupGloo>(store, env.rank, env.world_size,
                                                       gloo_options);
  }
#endif
  (void)store;
  (void)env;
  (void)options;
  SYMFM6D_THROW("the distributed backend '", backend,
                "' is not in this build (available: ", AvailableBackends(), ")");
}

}  // namespace

std::shared_ptr<ProcessGroup> ProcessGroup::Connect(const LaunchEnv& env,
                                                    const GroupOptions& options,
                                                    const torch::Device& device) {
  env.Check();
  options.Check();
  std::shared_ptr<ProcessGroup> group(new ProcessGroup());
  group->rank_ = env.rank;
  group->world_size_ = env.world_size;
  group->device_ = device;
  group->options_ = options;
  std::string backend = options.backend;
  if (backend == "auto") backend = device.is_cuda() ? "nccl" : "gloo";
  SYMFM6D_CHECK(backend != "nccl" || device.is_cuda(),
                "train.dist_backend=nccl needs --device cuda (NCCL reduces CUDA tensors)");
  SYMFM6D_CHECK(backend != "gloo" || device.is_cpu(),
                "train.dist_backend=gloo is used with --device cpu here (CUDA tensors go "
                "through NCCL: train.dist_backend=nccl or auto)");
  group->backend_ = backend;
  group->impl_ = std::make_unique<Impl>();
  const std::string where = env.master_addr + ":" + std::to_string(env.master_port);
  try {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<uint16_t>(env.master_port);
    store_options.isServer = env.rank == 0 && !env.agent_store;
    store_options.numWorkers = static_cast<size_t>(env.world_size);
    store_options.waitWorkers = !env.agent_store;
    store_options.timeout = Milliseconds(options.timeout_s);
    c10::intrusive_ptr<c10d::Store> store =
        c10::make_intrusive<c10d::TCPStore>(env.master_addr, store_options);
    if (env.agent_store) {
      const char* restarts = std::getenv("TORCHELASTIC_RESTART_COUNT");
      store = c10::make_intrusive<c10d::PrefixStore>(
          std::string("/worker/attempt_") + (restarts != nullptr ? restarts : "0"), store);
    }
    group->impl_->store = store;
    group->impl_->pg = CreateBackend(
        backend, c10::make_intrusive<c10d::PrefixStore>("symfm6d/default", store), env, options);
  } catch (const core::Error&) {
    throw;
  } catch (const std::exception& e) {
    SYMFM6D_THROW("distributed: rank ", env.rank, " of ", env.world_size,
                  " could not join the others through the store at ", where, " (", ShortMessage(e),
                  "); check MASTER_ADDR / MASTER_PORT, that every rank was ",
                  "started, and train.dist_timeout_s (", options.timeout_s, " s)");
  }
  SYMFM6D_LOG_INFO("distributed: rank {} of {} joined through {} ({}, {})", env.rank,
                   env.world_size, where, backend, device.str());
  return group;
}

std::shared_ptr<ProcessGroup> ProcessGroup::NewGroup(const std::string& name) {
  SYMFM6D_CHECK(impl_->groups.emplace(name, 1).second, "distributed: group '", name,
                "' created twice");
  std::shared_ptr<ProcessGroup> group(new ProcessGroup());
  group->rank_ = rank_;
  group->world_size_ = world_size_;
  group->device_ = device_;
  group->options_ = options_;
  group->backend_ = backend_;
  group->impl_ = std::make_unique<Impl>();
  group->impl_->store = impl_->store;
  LaunchEnv env;
  env.rank = rank_;
  env.world_size = world_size_;
  env.local_world_size = world_size_;
  env.local_rank = rank_;
  try {
    group->impl_->pg = CreateBackend(
        backend_, c10::make_intrusive<c10d::PrefixStore>("symfm6d/" + name, impl_->store), env,
        options_);
  } catch (const core::Error&) {
    throw;
  } catch (const std::exception& e) {
    Fail("creating the group '" + name + "'", e);
  }
  return group;
}

ProcessGroup::~ProcessGroup() {
  if (!impl_) return;
  if (abandoned_ || std::uncaught_exceptions() > 0) {
    // c10d's worker threads may wait on a dead peer; destroying them would block the exit.
    impl_->pg.release();
    impl_->store.release();
  }
}

void ProcessGroup::Fail(const std::string& what, const std::exception& e) {
  abandoned_ = true;
  SYMFM6D_THROW("distributed (", backend_, "): ", what, " failed on rank ", rank_, " of ",
                world_size_, ": ", ShortMessage(e),
                ". Another process has probably exited (see its error) or stopped responding "
                "(train.dist_timeout_s = ",
                options_.timeout_s, " s)");
}

void ProcessGroup::AllReduce(torch::Tensor& tensor, bool max) {
  try {
    std::vector<torch::Tensor> tensors{tensor};
    c10d::AllreduceOptions opts;
    opts.reduceOp = max ? c10d::ReduceOp::MAX : c10d::ReduceOp::SUM;
    impl_->pg->allreduce(tensors, opts)->wait();
  } catch (const std::exception& e) {
    Fail("an all-reduce", e);
  }
}

Work ProcessGroup::AllReduceAsync(torch::Tensor tensor, const std::string& what) {
  try {
    std::vector<torch::Tensor> tensors{tensor};
    auto work = impl_->pg->allreduce(tensors);
    return Work([this, work, what, tensor]() {
      try {
        work->wait();
      } catch (const std::exception& e) {
        Fail(what, e);
      }
    });
  } catch (const core::Error&) {
    throw;
  } catch (const std::exception& e) {
    Fail(what, e);
  }
}

void ProcessGroup::Broadcast(torch::Tensor& tensor, int root) {
  try {
    std::vector<torch::Tensor> tensors{tensor};
    c10d::BroadcastOptions opts;
    opts.rootRank = root;
    impl_->pg->broadcast(tensors, opts)->wait();
  } catch (const std::exception& e) {
    Fail("a broadcast from rank " + std::to_string(root), e);
  }
}

void ProcessGroup::BroadcastAll(const std::vector<torch::Tensor>& tensors, int root) {
  torch::NoGradGuard no_grad;
  std::map<c10::ScalarType, std::vector<torch::Tensor>> by_type;
  for (const torch::Tensor& t : tensors) {
    if (t.defined() && t.numel() > 0) by_type[t.scalar_type()].push_back(t);
  }
  for (auto& [type, list] : by_type) {
    std::vector<torch::Tensor> flat;
    flat.reserve(list.size());
    for (const torch::Tensor& t : list) flat.push_back(t.detach().reshape(-1).to(device_));
    torch::Tensor buffer = torch::cat(flat);
    Broadcast(buffer, root);
    int64_t offset = 0;
    for (torch::Tensor t : list) {
      t.copy_(buffer.narrow(0, offset, t.numel()).view(t.sizes()));
      offset += t.numel();
    }
  }
}

void ProcessGroup::BroadcastString(std::string* text, int root) {
  const auto on_device = torch::TensorOptions().device(device_);
  torch::Tensor size =
      torch::full({1}, static_cast<int64_t>(text->size()), on_device.dtype(torch::kInt64));
  Broadcast(size, root);
  const int64_t n = size.cpu().item<int64_t>();
  torch::Tensor bytes = torch::empty({std::max<int64_t>(n, 1)}, on_device.dtype(torch::kUInt8));
  if (rank_ == root && n > 0) {
    bytes.copy_(torch::from_blob(text->data(), {n}, torch::kUInt8));
  }
  Broadcast(bytes, root);
  if (rank_ != root) {
    const torch::Tensor cpu = bytes.cpu().contiguous();
    text->assign(reinterpret_cast<const char*>(cpu.data_ptr<uint8_t>()), static_cast<size_t>(n));
  }
}

void ProcessGroup::Barrier() {
  try {
    impl_->pg->barrier()->wait();
  } catch (const std::exception& e) {
    Fail("a barrier", e);
  }
}

void ProcessGroup::AgreeOrThrow(bool ok, const std::string& what) {
  torch::Tensor failed = torch::full({1}, ok ? 0.0f : 1.0f, torch::TensorOptions().device(device_));
  AllReduce(failed);
  const int n = static_cast<int>(failed.cpu().item<float>());
  if (ok && n > 0) {
    abandoned_ = true;
    SYMFM6D_THROW("distributed: ", n, " other rank(s) failed ", what,
                  " (their error is in their output); rank ", rank_, " stops too");
  }
}

}  // namespace symfm6d::distributed
