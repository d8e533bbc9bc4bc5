// The local launcher behind `symfm6d_train --nproc N`: starts N copies of a program on this
// machine with torchrun's environment (MASTER_ADDR=127.0.0.1, a free MASTER_PORT unless one is
// set, RANK = LOCAL_RANK = i, WORLD_SIZE = LOCAL_WORLD_SIZE = N), waits for them, and as torchrun
// does, stops the others (SIGTERM, then SIGKILL after a grace period) as soon as one fails.
#pragma once

#include <string>
#include <vector>

namespace symfm6d::distributed {

struct LaunchOptions {
  int nproc = 1;
  double grace_s = 10.0;  ///< Between SIGTERM and SIGKILL for the survivors of a failure.
  void Check() const;
};

/// A TCP port on 127.0.0.1 that was free a moment ago (the kernel's choice).
int FreeLocalPort();

/// Runs `program` with `args` (argv[1..]) in nproc processes; returns 0 when every one exited
/// with 0, otherwise 1 after printing which rank failed and how. SIGINT and SIGTERM sent to the
/// launcher are passed on to the workers.
int LaunchLocal(const std::string& program,
                const std::vector<std::string>& args,
                const LaunchOptions& options);

/// This process's executable (/proc/self/exe).
std::string SelfExecutable();

}  // namespace symfm6d::distributed
