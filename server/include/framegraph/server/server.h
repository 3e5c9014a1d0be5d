#pragma once

#include <memory>
#include <string>

#include <spdlog/logger.h>

#include "framegraph/config.pb.h"

namespace framegraph::server {

/// framegraphd's service: a core::FrameGraph fed from the transform topics and queried over the
/// request/reply channel, plus pose streams and 1 Hz stats.
///
/// The parts (each its own file, each testable alone): Dispatcher (what every op means),
/// Ingest (transforms in), PoseStreams, StatsCollector, Scheduler (timers), WorkQueue (fair
/// queued work) and transport::ServerChannel (requests in, replies out, per-client state).
///
/// Threading model:
///  - Ingest: Cyclone's listener threads take transform samples and Set them into the graph
///    (the graph serialises writers internally; readers never wait for them).
///  - Requests: a single-op request is answered on the Cyclone listener thread that delivered
///    it (no thread hand-off, ~12 µs each on the target VM). Batches, big replies (frames, graph)
///    and the requests of a client far over its share of the receive thread go to the WorkQueue,
///    whose low-priority workers give clients turns round-robin.
///  - wait_for_transform registers FrameGraph::AddTransformableRequest; the answer is written by
///    whichever thread's Set made it possible. Timeouts, rate-based pose streams, frame expiry
///    and stats run on one scheduler thread.
///  - Reply writers are created and deleted only on the channel's owner thread, never in a
///    listener (transport/server_channel.h says why).
///
/// Construction starts everything; the destructor (or Stop) stops it. Non-copyable.
class Server {
 public:
  struct Loggers {
    std::shared_ptr<spdlog::logger> server;
  };
  /// What framegraphd knows of its own DDS Security identity (main.cc reads it from the Cyclone
  /// configuration): the RFC 2253 subject of its identity certificate, "" when it has none or it
  /// could not be read. It forms the default of authorization.mutatingSubjects (authorization.h).
  struct Identity {
    std::string subject;
  };
  Server(const config::ServerConfig& config, Loggers loggers, Identity identity = {});
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Stops serving; idempotent and thread-safe.
  void Stop();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace framegraph::server
