#pragma once

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <spdlog/logger.h>

#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/core/service.h"
#include "framegraph/snapshot.pb.h"

namespace framegraph::server {

/// The snapshot file: an 8-byte magic ("FGSNAP1\n"), the payload's length (uint64, little
/// endian), its CRC-32, then the binary protobuf framegraph.snapshot.Snapshot.
///
/// Load: std::nullopt when the file does not exist; std::runtime_error naming the file and what is
/// wrong (wrong magic, truncated at byte N of M, CRC mismatch, not a Snapshot) otherwise: a bad
/// snapshot is never read as half a graph. Save: to PATH.tmp, fsynced, renamed over PATH, and the
/// directory fsynced, so a crash at any moment leaves the old snapshot or the new one.
std::optional<snapshot::Snapshot> LoadSnapshot(const std::string& path);
void SaveSnapshot(const std::string& path, const snapshot::Snapshot& snapshot);

/// What only the server holds, kept for its snapshot: the latest transform per child set through
/// the service's set op, and the pose streams created at run time. Saving is a group commit:
/// Flush() returns once everything recorded before it is on disk, and concurrent callers share one
/// write. With an empty path nothing is written (Flush() is a no-op).
///
/// Thread-safety: every method may be called from any thread. Non-copyable.
class DurableState {
 public:
  DurableState(std::string path, std::string server_id, std::shared_ptr<spdlog::logger> log);
  DurableState(const DurableState&) = delete;
  DurableState& operator=(const DurableState&) = delete;

  bool durable() const { return !path_.empty(); }
  const std::string& path() const { return path_; }

  void RecordSet(const core::SetRequest& set);
  void RecordStreamCreated(const core::CreateStreamOp& op);
  void RecordStreamDeleted(const std::string& name);
  /// Everything recorded so far, on disk. kInvalidArgument with the OS error if the write failed
  /// (the set is then refused rather than acknowledged without being durable).
  core::Status Flush();

  /// The state as a snapshot message (for Save, and for tests).
  snapshot::Snapshot ToSnapshot() const;

 private:
  const std::string path_;
  const std::string server_id_;
  std::shared_ptr<spdlog::logger> log_;
  mutable std::mutex mutex_;
  std::condition_variable written_;
  std::map<std::string, core::SetRequest> transforms_;     // by child
  std::map<std::string, core::CreateStreamOp> streams_;    // by name
  std::uint64_t recorded_ = 0;  // version of the state
  std::uint64_t durable_ = 0;   // version on disk
  bool writing_ = false;
};

/// A snapshot's transforms as set requests, and its streams as create ops (for restore).
std::vector<core::SetRequest> TransformsOf(const snapshot::Snapshot& snapshot);
std::vector<core::CreateStreamOp> StreamsOf(const snapshot::Snapshot& snapshot);

}  // namespace framegraph::server
