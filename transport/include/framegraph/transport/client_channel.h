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
/// Replies reach `on_reply` on the Cyclone thread that delivered them (no hand-off).
/// Thread-safety: Send and the accessors may be called from any thread.
/// Non-copyable, non-movable.
class ClientChannel {
 public:
  using ReplyHandler = std::function<void(const framegraph_wire_Reply& reply)>;

  ClientChannel(dds_entity_t participant, ReplyHandler on_reply);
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

  ReplyHandler on_reply_;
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
