// framegraph-load: concurrent clients against framegraphd, every reply checked against a known
// analytic trajectory that a background publisher streams into the server.
//
//   framegraph-load [--server spawn|connect] [--domain N] [--clients N] [--client-mode threads|processes]
//                   [--api sync|callback] [--pipeline D]
//                   [--mix lookup|lookup-interp|batch|convert|mixed] [--batch-size B]
//                   [--frames F] [--depth D] [--publish-hz R] [--duration S | --requests K] [--json]
//                   [--flooder [--flooder-batch-size B] [--flooder-pipeline P]]
//
// Clients are each their own DDS participant (framegraph::client::Client). In --client-mode processes
// (the default) each client is a child process (this binary re-executed with --worker-*; the
// handshake is in worker.h), which gives every client its own Cyclone receive threads as separate
// programs have; in threads mode all clients share one process (and so one Cyclone domain
// instance and receive thread), as components of one container do. --api sync makes blocking
// calls, one in flight per client; --api callback chains callback-style calls from their
// completions, --pipeline D in flight per client; --server-cpus/--client-cpus place the processes
// on CPUs. docs/performance.md measures these client models side by side, with their CPU per
// request. --flooder measures fairness: the normal clients alone, then beside one client that
// floods the server (issue 11 §6).
//
// Latency is measured per request (send to reply, steady clock) and every raw sample is kept:
// percentiles come from the sorted union of all clients' samples (no averages of averages).
//
// The pieces: options.h (the command line), checker.h (requests and their checks), clients.h
// (one client's loop), worker.h (the worker handshake), server_launcher.h (the spawned
// framegraphd), publisher.h, machine.h (CPU placement and load), report.h (JSON and table), and
// run.h (a whole run).
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "options.h"
#include "run.h"

int main(int argc, char** argv) {
  framegraph::load::Options o;
  const int exit_code = framegraph::load::ParseCommandLine(argv[0], std::vector<std::string>(argv + 1, argv + argc), &o);
  if (exit_code >= 0) return exit_code;
  try {
    return o.worker_first >= 0 ? framegraph::load::WorkerMain(o) : framegraph::load::Run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "framegraph-load: %s\n", e.what());
    framegraph::load::KillAllTracked();
    return 2;
  }
}
