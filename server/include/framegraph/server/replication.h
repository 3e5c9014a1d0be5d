#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <dds/dds.h>
#include <spdlog/logger.h>

#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/transport/entity.h"

namespace framegraph::server {

/// Sets accepted through the service reach every replica (issue 13 §3).
///
/// The replica that accepts a set publishes it like any transform publisher, with authority
/// "framegraph-service:<server id>": a dynamic one on framegraph/tf, a static one on
/// framegraph/tf_static, where it republishes its whole set of service statics in one sample
/// (TRANSIENT_LOCAL, KEEP_LAST 1, like tf2's static broadcaster), so a replica that starts later
/// gets all of them from any survivor. Then it waits, bounded by `ack_timeout`, until every matched
/// reader has acknowledged (dds_wait_for_acks), and only then is the set acknowledged to the
/// client. Publish therefore runs on a worker thread, never on a Cyclone thread.
///
/// The other replicas ingest those samples like any other (Ingest) and hand service sets (by the
/// authority prefix) to Adopt(): a static joins their own republished set, so the statics survive
/// as long as any replica does. Adopt republishes only when the set changed, so two replicas do not
/// echo each other: A's sample makes B republish once; B's sample changes nothing at A.
///
/// Two replicas that accept different values for one static child within kConflictWindow of each
/// other would otherwise adopt each other's value for ever. Such a conflict is settled without
/// messages: the larger authority wins. The loser adopts the winner's value; the winner keeps its
/// own and republishes it, so the loser sees it even if it had adopted before. An entry that was
/// adopted (not accepted here), or accepted longer ago, always takes the newer value.
///
/// What the bounded wait means: when it times out (a replica killed with -9 stays matched until its
/// lease expires), the set is acknowledged anyway and the timeout is logged and counted: a dead
/// replica must not stop sets for its lease. Dynamic sets reach the replicas alive at the time
/// (framegraph/tf is VOLATILE); a late joiner gets statics only (and dynamic data goes stale by
/// the frame expiry anyway).
///
/// Thread-safety: every method may be called from any thread. Non-copyable.
class Replication {
 public:
  static constexpr std::string_view kAuthorityPrefix = "framegraph-service:";

  Replication(dds_entity_t participant, const std::string& server_id, std::chrono::milliseconds ack_timeout,
              std::shared_ptr<spdlog::logger> log);
  Replication(const Replication&) = delete;
  Replication& operator=(const Replication&) = delete;

  /// "framegraph-service:<server id>".
  const std::string& authority() const { return authority_; }
  static bool IsServiceAuthority(std::string_view authority) { return authority.starts_with(kAuthorityPrefix); }

  /// Publishes an accepted `set` and waits for the acknowledgements (bounded). Not on a Cyclone
  /// thread. An error only when the write itself fails.
  core::Status Publish(const core::SetRequest& set);
  /// A service set of another replica, ingested: statics join the republished set (written only if
  /// that changed it). Never from an ingest listener: the write would reach that listener's own
  /// reader, and Cyclone's thread would wait for itself.
  void Adopt(const core::SetRequest& set, std::string_view from_authority);
  static constexpr std::chrono::seconds kConflictWindow{1};

  std::uint64_t ack_timeouts() const;
  /// The participants whose readers both replication writers have matched, named as PeerState's
  /// server_id: the replicas a set accepted now would reach (catch_up.h). Not for hot paths.
  std::vector<std::string> ReachedParticipants() const;

 private:
  struct Kept {
    core::SetRequest set;
    bool local = false;  ///< accepted here (Publish), not adopted
    std::chrono::steady_clock::time_point changed;
  };
  /// Under mutex_: whether `set` changes the kept statics (and keeps it if so).
  bool KeepStaticLocked(const core::SetRequest& set, bool local);
  core::Status WriteStaticsLocked();

  const std::string authority_;
  const dds_duration_t ack_timeout_;
  std::shared_ptr<spdlog::logger> log_;
  mutable std::mutex mutex_;
  std::map<std::string, Kept> statics_;  // by child
  std::uint64_t ack_timeouts_ = 0;
  transport::Entity tf_topic_;
  transport::Entity tf_static_topic_;
  transport::Entity tf_writer_;
  transport::Entity tf_static_writer_;
};

}  // namespace framegraph::server
