#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <dds/dds.h>
#include <spdlog/logger.h>

#include "framegraph/core/result.h"
#include "framegraph/core/service.h"
#include "framegraph/transport/entity.h"

namespace framegraph::server {

/// Pose-stream definitions reach every replica (issue 13: pose streams continue from a survivor).
///
/// The replica that accepts a create or delete publishes the stream's definition on
/// framegraph/pose_streams (RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per stream name) and waits,
/// bounded by `ack_timeout`, for every matched reader (the other replicas) before the client hears
/// "ok", as Replication does for sets. A deletion is a tombstone. Each replica applies what it
/// receives and republishes it as its own, so a replica that starts late gets every stream from any
/// survivor, also after the replica that accepted it has died. Every replica then runs every stream
/// and publishes its samples; subscribers take one writer's (OWNERSHIP EXCLUSIVE, topics.h).
///
/// Versions order the definitions of one name: a create takes the accepting replica's wall clock
/// (ns), at least the last known version + 2; its deletion is that version + 1. A definition
/// whose version is not above the known one changes nothing and is not republished, so replicas
/// do not echo each other.
///
/// Thread-safety: Accepted* from worker threads, Receive() only from a thread that is not the
/// reader's listener (the server's scheduler); the listener only hands samples to `on_sample`.
/// Non-copyable.
class StreamReplication {
 public:
  /// A definition to apply: `deleted` false = (re)create with `op`, true = delete `op.name`.
  struct Change {
    core::CreateStreamOp op;
    bool deleted = false;
    std::int64_t version = 0;
  };
  /// `on_change` runs on Cyclone's listener thread for every sample received: it must only
  /// enqueue (the server posts it to its scheduler, which calls Apply()).
  StreamReplication(dds_entity_t participant, std::chrono::milliseconds ack_timeout,
                    std::function<void(Change)> on_change, std::shared_ptr<spdlog::logger> log);
  ~StreamReplication();
  StreamReplication(const StreamReplication&) = delete;
  StreamReplication& operator=(const StreamReplication&) = delete;

  /// This replica accepted `op` (it exists here now): published, and waited for.
  core::Status AcceptedCreate(const core::CreateStreamOp& op);
  /// This replica deleted `name`.
  core::Status AcceptedDelete(const std::string& name);
  /// Whether a received change is newer than what this replica knows; if so it is recorded and
  /// republished as this replica's own. The caller then applies it to its streams.
  bool Adopt(const Change& change);

 private:
  core::Status WriteLocked(const std::string& name, const Change& change);
  void Wait(const std::string& name);
  static void OnData(dds_entity_t reader, void* arg);

  const dds_duration_t ack_timeout_;
  std::function<void(Change)> on_change_;
  std::shared_ptr<spdlog::logger> log_;
  mutable std::mutex mutex_;
  std::map<std::string, Change> known_;  // by stream name, tombstones included
  transport::Entity topic_;
  transport::Entity writer_;
  transport::Entity reader_;  // last: deleted first (waits for a running listener)
};

}  // namespace framegraph::server
