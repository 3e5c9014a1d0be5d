#pragma once

// framegraphd's shared-memory segment (docs/shared-memory.md): the POSIX object, the
// SegmentWriter the graph mirrors into, and its heartbeat. One per server, when
// config shared_memory.enabled (or --shm).

#include <cstdint>
#include <memory>

#include <spdlog/logger.h>

#include "framegraph/config.pb.h"
#include "framegraph/core/segment.h"
#include "framegraph/server/limits.h"
#include "framegraph/transport/shm.h"

namespace framegraph::server {

class SharedMemoryGraph {
 public:
  /// The segment for `cfg`, or nullptr when shared memory is off, or could not be created (then
  /// the reason is logged as a warning and the server serves over DDS only). Beats once.
  static std::unique_ptr<SharedMemoryGraph> Create(const config::ServerConfig& cfg, const ServerLimits& limits,
                                                   spdlog::logger& log);
  SharedMemoryGraph(const SharedMemoryGraph&) = delete;
  SharedMemoryGraph& operator=(const SharedMemoryGraph&) = delete;

  core::SegmentWriter* writer() { return writer_.get(); }
  /// Readers call the segment stale after this long without a beat; Beat at least 5 times as often.
  static constexpr std::chrono::milliseconds kBeatPeriod{100};
  /// The heartbeat, and a warning for frames refused or samples truncated since the last one
  /// (the writer's counters are read without the graph's lock: a late count only delays the log).
  void Beat(spdlog::logger& log);
  /// Readers may answer from the segment: called once the server serves (after its catch-up).
  void Serve() { writer_->Serve(); }
  /// Readers leave the segment (state closed); the object is unlinked on destruction.
  void Close();

  /// For /metrics (any thread): the segment's size, frames it had no slot for, and samples
  /// dropped from its full rings (core::SegmentWriter's counters).
  std::uint64_t bytes() const { return owner_->size(); }
  std::uint64_t frames_refused() const { return writer_->frames_refused(); }
  std::uint64_t history_truncations() const { return writer_->history_truncations(); }

 private:
  SharedMemoryGraph() = default;
  std::unique_ptr<transport::ShmSegmentOwner> owner_;
  std::unique_ptr<core::SegmentWriter> writer_;
  std::uint64_t logged_refused_ = 0;
  std::uint64_t logged_truncations_ = 0;
};

}  // namespace framegraph::server
