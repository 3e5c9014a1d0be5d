#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>

#include <dds/dds.h>

#include "framegraph.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"

namespace framegraph::transport {

/// Client side: a request writer and a reply reader in the client's own reply partition (see
/// ServerChannel in server_channel.h), whose topic also carries a filter that accepts only replies keyed with this
/// client's id. The client id is the reply reader's GUID.
///
/// Replies reach `on_reply` on the Cyclone thread that delivered them (no hand-off). `on_matched`,
/// if given, is called on a Cyclone thread whenever the request writer's set of matched server
/// readers changes (a server appeared, or one's lease expired), so a caller can wait for a server
/// without polling. Both are listener callbacks: they must not create or delete DDS entities.
/// Thread-safety: TrySend and the accessors may be called from any thread.
/// Non-copyable, non-movable.
class ClientChannel {
 public:
  using ReplyHandler = std::function<void(const framegraph_wire_Reply& reply)>;
  using MatchedHandler = std::function<void()>;

  ClientChannel(dds_entity_t participant, ReplyHandler on_reply, MatchedHandler on_matched = {});
  ~ClientChannel();
  ClientChannel(const ClientChannel&) = delete;
  ClientChannel& operator=(const ClientChannel&) = delete;

  const Guid128& id() const { return id_; }
  /// The request writer has matched a server's request reader. (The server makes its reply
  /// writer for this client on the first request and parks that reply until it has matched.)
  bool Connected() const;
  /// Polls Connected() until true or `timeout`; returns Connected().
  bool WaitConnected(std::chrono::nanoseconds timeout) const;
  /// Writes a request; its header.client_* must be id(). Returns false, having sent nothing,
  /// while Cyclone throttles the request writer (too much unacknowledged data: try again once
  /// the server has acknowledged, i.e. after Cyclone's receive thread has run). Throws DdsError
  /// on any other failure. Small requests are never throttled: the request writer is KEEP_LAST
  /// (RequestWriterQos), so its history, and with it the unacknowledged data Cyclone counts, holds
  /// at most that many samples even while a dead server's reader is still matched.
  bool TrySend(const framegraph_wire_Request& request);

  /// Replies taken that were addressed to another client (the filter makes this 0).
  std::uint64_t foreign_replies() const { return foreign_.load(std::memory_order_relaxed); }
  std::uint64_t replies() const { return replies_.load(std::memory_order_relaxed); }

 private:
  static bool Filter(const void* sample, void* arg);
  static void OnReplyData(dds_entity_t reader, void* arg);
  static void OnRequestMatched(dds_entity_t writer, dds_publication_matched_status_t status, void* arg);

  ReplyHandler on_reply_;
  MatchedHandler on_matched_;
  Guid128 id_;
  std::atomic<std::uint64_t> filter_hi_{0};
  std::atomic<std::uint64_t> filter_lo_{0};
  std::atomic<std::uint64_t> foreign_{0};
  std::atomic<std::uint64_t> replies_{0};
  Entity request_topic_;
  Entity reply_topic_;
  Entity request_writer_;
  Entity subscriber_;
  Entity reply_reader_;
};

}  // namespace framegraph::transport
