#pragma once

// The framegraphd a run spawns (--server spawn): the shared testing::ServerProcess, started on
// the run's CPUs, and what /proc says about it.
#include <sys/types.h>

#include <memory>
#include <string>

#include "framegraph/testing/server_process.h"
#include "options.h"

namespace framegraph::load {

/// Starts the framegraphd beside this binary on o.domain (with o.cyclone_config), placed on
/// o.server_cpus when given. Throws std::runtime_error when it cannot be started or placed.
std::unique_ptr<testing::ServerProcess> SpawnServer(const Options& o);

/// A process's CPU time and peak RSS from /proc (-1 each when unreadable).
struct ProcStats {
  double cpu_s = -1;
  long peak_rss_kb = -1;
};
ProcStats ReadProcStats(pid_t pid);

/// The directory of this binary (where framegraphd and the workers' binary are).
std::string SelfDir();

}  // namespace framegraph::load
