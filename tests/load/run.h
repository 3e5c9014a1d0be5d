#pragma once

// A whole framegraph-load run (the parent process) and a worker process's main.
#include "options.h"

namespace framegraph::load {

/// Runs the load `o` describes and prints its report; returns the exit code (0, 1 when --check
/// failed, 2 when the run could not be set up). Throws on setup failures the caller reports.
int Run(Options o);

/// The main of a worker process (o.worker_first >= 0): its clients, phase after phase, over the
/// channel on stdin/stdout (worker.h).
int WorkerMain(const Options& o);

/// Kills every child process this one started (the watchdog's and main's last resort).
void KillAllTracked();

}  // namespace framegraph::load
