#pragma once

// One load client: a framegraph::client::Client making the run's requests, phase after phase, every
// reply checked (checker.h).
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "framegraph/client/client.h"
#include "checker.h"
#include "options.h"
#include "trajectory.h"
#include "worker.h"

namespace framegraph::load {

using client::Client;
using client::ClientOptions;

/// The Client options of a run's clients.
ClientOptions MakeClientOptions(const Options& o);

/// Runs client number `index` of a run (its request stream is seeded by o.seed and index). With
/// --api sync it makes blocking calls, one in flight; with --api callback it keeps o.pipeline
/// callback-style calls in flight, each completion (on the client's Cyclone receive thread)
/// checking its reply and sending the next request, the way ddsperf's listener-mode ping does.
/// Thread-safety: RunPhase is called by one thread at a time.
class ClientRunner {
 public:
  ClientRunner(const Options& o, int index, Client& client);
  ClientRunner(const ClientRunner&) = delete;
  ClientRunner& operator=(const ClientRunner&) = delete;

  /// Runs one phase: from phase.start_ns (steady) until phase.end_ns or phase.max_requests (0: no
  /// limit) requests; returns when every call of the phase has completed (each by its reply or
  /// its timeout, so this is bounded by end_ns plus one timeout).
  ClientResult RunPhase(const Phase& phase);

 private:
  void RunSync(const Phase& phase, ClientResult* out);
  void RunCallback(const Phase& phase, ClientResult* out);
  /// Callback mode: sends one more request unless the phase's bounds are reached; the lock is
  /// released around the send. Returns whether it sent.
  bool SendNextLocked(std::unique_lock<std::mutex>& lock);
  void OnDone(const std::vector<Expectation>& ex, const std::vector<core::ServiceResult>& results,
              std::int64_t t_send);

  const Options& o_;
  Client& client_;
  const Trajectory traj_;
  const std::int64_t period_ns_;
  RequestMaker maker_;
  // Callback mode: completions of one client can run on different threads (reply, timeout).
  std::mutex mutex_;
  std::condition_variable done_cv_;
  Phase phase_;
  ClientResult* out_ = nullptr;
  std::int64_t sent_ = 0;
  int in_flight_ = 0;
};

}  // namespace framegraph::load
