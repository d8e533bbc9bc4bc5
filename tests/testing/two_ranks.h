// Two ranks of one data-parallel group in one test process: two threads joined through a
// TCPStore on 127.0.0.1 and Gloo, exactly as two processes would be.
#pragma once

#include "symfm6d/distributed/launch.h"
#include "symfm6d/distributed/process_group.h"

#include <exception>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

namespace symfm6d::testing {

/// Runs body(group) on two threads as ranks 0 and 1 (CPU, `timeout_s` for every collective);
/// rethrows the first error (rank 0's before rank 1's) once both have returned.
inline void OnTwoRanks(const std::function<void(std::shared_ptr<distributed::ProcessGroup>)>& body,
                       double timeout_s = 30) {
  const int port = distributed::FreeLocalPort();
  std::exception_ptr errors[2];
  std::vector<std::thread> threads;
  for (int rank = 0; rank < 2; ++rank) {
    threads.emplace_back([&, rank] {
      try {
        distributed::LaunchEnv env;
        env.distributed = true;
        env.rank = rank;
        env.world_size = 2;
        env.local_rank = rank;
        env.local_world_size = 2;
        env.master_port = port;
        distributed::GroupOptions options;
        options.timeout_s = timeout_s;
        body(distributed::ProcessGroup::Connect(env, options, torch::kCPU));
      } catch (...) {
        errors[rank] = std::current_exception();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace symfm6d::testing
