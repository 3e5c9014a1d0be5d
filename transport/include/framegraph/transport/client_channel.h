#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include <dds/dds.h>

#include "framegraph.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"

namespace framegraph::transport {

/// Client side: one request writer per server replica, each in that replica's request partition
/// (ServerPartition in topics.h), and a reply reader in the client's own reply partition (see
/// ServerChannel in server_channel.h), whose topic also carries a filter that accepts only replies
/// keyed with this client's id. The client id is the reply reader's GUID.
///
/// Replicas. The channel watches the builtin DCPSSubscription topic for request readers in a
/// partition "framegraph.server.<prefix>" whose prefix is their own participant's; each one is a
/// replica, named by its participant GUID (ParticipantOf). The listener only records what it sees
/// and calls `on_servers`; the request writers are created and deleted by SyncServers(), which the
/// owner calls on a thread of its own (the client's executor), never a listener: a writer is made
/// once per replica and kept while the replica's reader lives (Cyclone 0.10.2 keeps ~1.4 kB for
/// every endpoint ever created, so nothing here is made per call).
///
/// Replies reach `on_reply` on the Cyclone thread that delivered them (no hand-off), with the
/// replica that wrote them (from the reply writer's GUID prefix; {0,0} if it could not be told).
/// `on_matched`, if given, is called on a Cyclone thread whenever a request writer's set of
/// matched server readers changes. `on_servers`, if given, when the set of discovered replicas
/// changes. All three are listener callbacks: they must not create or delete DDS entities.
/// Thread-safety: TrySend and the accessors may be called from any thread; SyncServers (and
/// WaitConnected, which calls it) from any thread but a listener.
/// Non-copyable, non-movable.
class ClientChannel {
 public:
  using ReplyHandler = std::function<void(const framegraph_wire_Reply& reply, const Guid128& server)>;
  using SimpleReplyHandler = std::function<void(const framegraph_wire_Reply& reply)>;
  using Handler = std::function<void()>;

  ClientChannel(dds_entity_t participant, ReplyHandler on_reply, Handler on_matched = {}, Handler on_servers = {});
  /// For callers that do not care which replica answered.
  ClientChannel(dds_entity_t participant, SimpleReplyHandler on_reply, Handler on_matched = {});
  ~ClientChannel();
  ClientChannel(const ClientChannel&) = delete;
  ClientChannel& operator=(const ClientChannel&) = delete;

  const Guid128& id() const { return id_; }

  /// Creates a request writer for each replica discovered since the last call and deletes those
  /// of replicas whose request reader has gone. Returns the replicas with a writer, in the order
  /// they were discovered. Not from a listener.
  std::vector<Guid128> SyncServers();
  /// Replicas with a request writer now (a snapshot).
  std::vector<Guid128> Servers() const;

  /// Some request writer has matched its replica's request reader.
  bool Connected() const;
  /// The writer for `server` exists and has matched its reader.
  bool Connected(const Guid128& server) const;
  /// SyncServers() and polls Connected() until true or `timeout`; returns Connected().
  bool WaitConnected(std::chrono::nanoseconds timeout);

  enum class SendOutcome { kSent, kThrottled, kNoSuchServer };
  /// Writes a request to `server`; its header.client_* must be id(). kThrottled, having sent
  /// nothing, while Cyclone throttles that writer (too much unacknowledged data: try again once
  /// the server has acknowledged, i.e. after Cyclone's receive thread has run). Throws DdsError on
  /// any other failure. Small requests are never throttled: the request writers are KEEP_LAST
  /// (RequestWriterQos), so a writer's history, and with it the unacknowledged data Cyclone
  /// counts, holds at most that many samples even while a dead server's reader is still matched.
  SendOutcome TrySend(const Guid128& server, const framegraph_wire_Request& request);
  /// TrySend to the first connected replica (tests and tools with one server); false while
  /// throttled or with no connected replica.
  bool TrySend(const framegraph_wire_Request& request);

  /// Replies taken that were addressed to another client (the filter makes this 0).
  std::uint64_t foreign_replies() const { return foreign_.load(std::memory_order_relaxed); }
  /// Replies read from their bytes (ReplyView, transport/src/wire_view.h), not deserialised.
  std::uint64_t replies_read_in_place() const { return read_in_place_.load(std::memory_order_relaxed); }
  /// Replies the reply topic's filter kept out of the reader's cache (keyed for another client,
  /// or for a made-up one).
  std::uint64_t replies_refused() const { return refused_.load(std::memory_order_relaxed); }
  std::uint64_t replies() const { return replies_.load(std::memory_order_relaxed); }

 private:
  struct ServerWriter;
  struct Discovered {
    Guid128 server;
    std::string partition;
  };

  /// The reply topic's filter (the constructor says why it judges by instance handle).
  static bool Filter(const dds_sample_info_t* info, void* arg);
  /// Whether `handle` is the one Cyclone's key map holds for our key now.
  bool MatchesOurKey(dds_instance_handle_t handle) const;
  static void OnReplyData(dds_entity_t reader, void* arg);
  void TakeReplies(dds_entity_t reader);
  void DecodeReply(ddsi_serdata* sample, const dds_sample_info_t& info);
  void Deliver(const framegraph_wire_Reply& reply, const dds_sample_info_t& info);
  static void OnRequestMatched(dds_entity_t writer, dds_publication_matched_status_t status, void* arg);
  static bool WriterMatched(const ServerWriter& w);
  static void OnSubscriptionData(dds_entity_t reader, void* arg);
  void TakeSubscriptions(dds_entity_t reader);
  /// The replica that wrote the reply with publication handle `writer` (cached).
  Guid128 ReplySource(dds_instance_handle_t writer);

  ReplyHandler on_reply_;
  Handler on_matched_;
  Handler on_servers_;
  dds_entity_t participant_;
  Guid128 id_;
  // The filter's state. key_sample_ is written once, before key_ready_ is set.
  framegraph_wire_Reply key_sample_{};
  std::atomic<bool> key_ready_{false};
  std::atomic<dds_instance_handle_t> own_instance_{DDS_HANDLE_NIL};
  std::atomic<std::uint64_t> refused_{0};
  std::atomic<std::uint64_t> foreign_{0};
  std::atomic<std::uint64_t> read_in_place_{0};
  std::atomic<std::uint64_t> replies_{0};

  std::mutex discovered_mutex_;  // discovered_
  /// Replica request readers seen on the builtin topic, by instance handle.
  std::unordered_map<dds_instance_handle_t, Discovered> discovered_;
  std::mutex sources_mutex_;  // sources_
  std::unordered_map<dds_instance_handle_t, Guid128> sources_;
  std::mutex sync_mutex_;  // one SyncServers at a time
  mutable std::shared_mutex writers_mutex_;  // writers_ (shared while writing a request)
  std::vector<std::shared_ptr<ServerWriter>> writers_;

  Entity request_topic_;
  Entity reply_topic_;
  Entity subscriber_;
  Entity key_subscriber_;
  Entity key_reader_;  // declared before reply_reader_: destroyed after it (its filter uses it)
  Entity reply_reader_;
  Entity subscription_reader_;  // builtin DCPSSubscription
};

}  // namespace framegraph::transport
