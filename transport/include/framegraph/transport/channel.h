#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <dds/dds.h>

#include "framegraph.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"

namespace framegraph::transport {

/// Server side of the request/reply channel: a request reader and the keyed reply writer.
///
/// Requests are taken and handed to `handler` on the Cyclone thread that delivered them (a
/// listener), because every hand-off to another thread costs ~12 µs on the target machine; the
/// handler must not block (it may offload). Replies go out through Deliver().
///
/// Discovery race: a reply written before the reply writer has matched the asking client's reply
/// reader would be lost. Deliver() therefore checks the client id (= its reply reader's GUID)
/// against the writer's matched subscriptions and parks the send until that reader matches.
///
/// One reply writer per client, in that client's own partition (ReplyPartition()): a DDS writer
/// sends every sample to every matched reader, and a reader-side filter only drops it after it
/// has been received and deserialised, so one shared reply writer made each reply cost
/// O(clients) sends, wake-ups and deserialisations (measured: 16 client processes served 1.3k
/// req/s instead of 8k). The writer is created on the client's first request; its first reply
/// waits (parked) until it has matched. Writers of clients that went away are deleted by
/// RetryParked().
///
/// Thread-safety: Deliver and the accessors may be called from any thread.
/// Non-copyable, non-movable (Cyclone holds a pointer to it).
class ServerChannel {
 public:
  /// Called for each valid request sample, on a Cyclone listener thread. The sample is a loan
  /// valid only during the call.
  using RequestHandler = std::function<void(const framegraph_wire_Request& request)>;
  using Clock = std::chrono::steady_clock;

  /// How requests reach the handler: on Cyclone's listener thread (default: no hand-off), or on
  /// a dedicated thread blocked on a WaitSet (one hand-off per wake-up; kept for measurement).
  enum class Dispatch { kListener, kWaitSet };

  ServerChannel(dds_entity_t participant, RequestHandler handler, Dispatch dispatch = Dispatch::kListener);
  ~ServerChannel();
  ServerChannel(const ServerChannel&) = delete;
  ServerChannel& operator=(const ServerChannel&) = delete;

  /// Runs `send` now if `client`'s reply reader is matched, else parks it until it matches (or
  /// ExpireParked drops it). `send` runs without any channel lock held. The matched path does
  /// not allocate.
  template <typename Send>
  void Deliver(const Guid128& client, Send&& send) {
    if (!IsMatched(client)) {
      // A miss: a new client (its writer is made here), or the matched-listener has not run yet.
      // Ask Cyclone now, then park if the reader is really not matched; the park is re-checked
      // by RetryParked().
      EnsureWriter(client);
      RefreshMatched();
      std::lock_guard lock(mutex_);
      if (matched_.find(client) == matched_.end()) {
        parked_[client].push_back(Parked{Clock::now(), std::function<void()>(std::forward<Send>(send))});
        ++parked_count_;
        return;
      }
    }
    send();
  }
  /// Re-reads the writer's matched subscriptions and flushes what has become deliverable. Cheap
  /// when nothing is parked; the server calls it every few milliseconds.
  void RetryParked();
  /// Writes one reply sample through its client's writer (thread-safe). Returns false (and logs)
  /// on a DDS error or when the client has no writer.
  bool Write(const framegraph_wire_Reply& reply);

  /// Drops parked sends older than `max_age`; returns how many.
  std::size_t ExpireParked(Clock::duration max_age);
  std::size_t parked() const;
  std::size_t matched_clients() const;
  /// Requests taken that were invalid (e.g. samples the handler never saw).
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static void OnRequestData(dds_entity_t reader, void* arg);
  void TakeAndHandle(dds_entity_t reader);
  void WaitSetLoop();
  static void OnReplyMatched(dds_entity_t writer, dds_publication_matched_status_t status, void* arg);
  void RefreshMatched();
  /// Creates `client`'s reply writer (in its partition) if it has none.
  void EnsureWriter(const Guid128& client);
  bool IsMatched(const Guid128& client) const {
    std::lock_guard lock(mutex_);
    return matched_.find(client) != matched_.end();
  }

  RequestHandler handler_;
  struct Parked {
    Clock::time_point since;
    std::function<void()> send;
  };
  mutable std::mutex mutex_;
  std::unordered_set<Guid128, Guid128Hash> matched_;
  std::unordered_map<Guid128, std::vector<Parked>, Guid128Hash> parked_;
  std::size_t parked_count_ = 0;
  struct ClientWriter {
    Entity publisher;
    Entity writer;
  };
  // shared_ptr: Write() holds one while writing, so RetryParked() may drop a stale writer meanwhile.
  std::unordered_map<Guid128, std::shared_ptr<ClientWriter>, Guid128Hash> writers_;
  std::vector<Guid128> unmatched_;  // clients whose writer lost its reader: deleted by RetryParked
  std::atomic<std::uint64_t> dropped_{0};

  dds_entity_t participant_;
  Entity request_topic_;
  Entity reply_topic_;
  Entity request_reader_;
  Entity waitset_;
  Entity guard_;
  std::atomic<bool> stopping_{false};
  std::thread waitset_thread_;
};

/// The partition of the reply writer and reader of the client whose id (reply reader GUID) is
/// `client`: "framegraph.reply." and the 12-byte GUID prefix in hex, i.e. one partition per
/// participant, which both sides can compute (the client from its participant before its reader
/// exists, the server from the request header).
std::string ReplyPartition(const Guid128& client);

/// Client side: a request writer and a reply reader in the client's own reply partition (see
/// ServerChannel), whose topic also carries a filter that accepts only replies keyed with this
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
  /// on any other failure.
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
