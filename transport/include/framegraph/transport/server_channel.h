#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <array>
#include <atomic>
#include <deque>
#include <string>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include "framegraph.h"
#include "framegraph/core/result.h"
#include "framegraph/core/service.h"
#include "framegraph/transport/authenticated_subject.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/topics.h"

namespace framegraph::transport {

/// One request, decoded, from a client the channel has verified (see ServerChannel).
struct IncomingRequest {
  Guid128 client;
  /// The authenticated subject of the participant that wrote the request, if it is one of
  /// Options::subjects (authenticated_subject.h says how it is recognised); nullptr otherwise
  /// (another identity, or no DDS Security). Points into Options::subjects, which outlives the
  /// channel's handlers.
  const std::string* subject = nullptr;
  std::uint64_t seq = 0;
  std::chrono::steady_clock::time_point received;
  /// How many ops the sample declared. When it is 0 or above kMaxBatchOps, `ops` is empty: the
  /// request is answered with one INVALID_ARGUMENT result and nothing is decoded.
  std::uint32_t declared_ops = 0;
  /// The decoded ops; an op that could not be decoded is its Error.
  std::vector<core::Result<core::ServiceOp>> ops;
};

/// The server side of the request/reply channel: the request reader, and one reply writer per
/// reply partition (ReplyPartition(), topics.h: 256 buckets of clients), each created the first
/// time a client of its bucket is served and kept for the life of the channel.
///
/// Why partitions: a DDS writer sends every sample to every matched reader, and a reader-side
/// filter drops it only after receiving and deserialising it, so one shared reply writer made each
/// reply cost O(clients) sends (16 client processes served 1.3k req/s instead of 8k). Why a fixed
/// set of them: Cyclone 0.10.2 keeps ~1.4 kB for every endpoint ever created, and deleting a writer
/// blocks while it lingers for unacknowledged data, so per-client writers made the server grow
/// with every client that came and went and made shutdown (and eviction) wait.
///
/// Who asked. Under DDS Security the channel also tells which of a configured list of
/// authenticated subjects (Options::subjects) the client's participant is, from the GUID it has
/// just checked (authenticated_subject.h): computed once per client when its state is made, no DDS
/// call, and carried on each of its requests (IncomingRequest::subject).
///
/// Who gets state. A request names its client by the GUID of the client's reply reader. The
/// channel serves a client only once it has *shown itself*: the builtin DCPSSubscription topic
/// lists a reader with exactly that GUID, on framegraph/reply, in the client's reply partition, and
/// the request's writer belongs to the same participant (same GUID prefix). Until then its
/// requests wait, bounded (Options::max_unverified_requests, verify_timeout), and a made-up id
/// costs nothing but a slot in that bounded queue. Client state (a few words: the reader's handle,
/// parked replies) is capped (max_clients: the least recently used idle client is evicted) and is
/// reclaimed when the client's reader goes away. A reply for a client that has gone is dropped and
/// counted, never a reason to create anything.
///
/// The rule for entities: no DDS entity is created or deleted from a listener callback. Cyclone
/// runs listeners on its own threads (the receive thread among them), and dds_delete of a writer
/// waits for that writer's listeners and may linger waiting for acknowledgements that only the
/// receive thread can deliver: deleting a reply writer from the request listener deadlocked the
/// server (issue 11, defect 1). Reply writers are therefore created only on one owner thread of
/// this class (listeners record facts and enqueue commands for it) and deleted only by the
/// destructor; none is deleted while the channel serves.
///
/// Discovery race: a reply written before the writer has matched the client's reader would be
/// lost, so Reply() parks it until the writer has matched that very reader (checked by the
/// reader's instance handle, so any number of other readers in the partition, e.g. wildcard "*"
/// tools, changes nothing).
///
/// Big requests are decoded off the receive thread. Cyclone runs the request listener on its
/// receive thread, the one thread that takes every packet of the participant; deserialising and
/// decoding a 4096-op batch there took 2.7 ms, during which every other client's single lookup
/// waited (a flooding client pushed the others' p99 to 4-5x). The listener takes requests in their
/// serialized form (dds_takecdr); those over Options::inline_decode_bytes go, in arrival order, to
/// the channel's decoder thread, which runs at a low priority (Options::decoder_nice) and hands
/// them on exactly as the listener would. A writer's later requests follow its earlier ones
/// through that queue while it has any there, so each client's requests still reach the handler
/// in the order it sent them. The queue is bounded (Options::max_deferred_bytes).
///
/// Nor are they checked there. Cyclone's own sertype checks every sample's bytes on the receive
/// thread as it arrives, which for a 4096-op request was most of what remained of its cost there.
/// The request topic's reader therefore uses a raw sample type (src/raw_sample_type.h): the
/// receive thread only gathers the bytes, and the same check is made when the request is decoded,
/// inline for small ones, on the decoder thread for big ones. A request that fails it is refused
/// (counted in Counters::refused_requests), as Cyclone would have dropped it.
///
/// Thread-safety: Reply() and the accessors may be called from any thread. The request handler
/// runs on a Cyclone listener thread (or, for a request that waited for verification, on the
/// owner thread; for a big request, on the decoder thread). Non-copyable, non-movable (Cyclone holds pointers to it).
class ServerChannel {
 public:
  using Clock = std::chrono::steady_clock;

  struct Options {
    /// Clients with reply state (one DDS writer each) at most; beyond it the least recently used
    /// client with nothing in flight is evicted (it is re-admitted if it comes back).
    std::size_t max_clients = 4096;
    /// Replies parked per client while its writer has not matched yet; beyond, they are dropped.
    std::size_t max_parked_replies_per_client = 1024;
    /// Requests waiting for their client id to be verified, over all ids; beyond, refused.
    std::size_t max_unverified_requests = 1024;
    /// How long a request may wait for its client's reply reader to be discovered.
    std::chrono::milliseconds verify_timeout{3000};
    /// How long replies may stay parked waiting for a client's writer to match its reader.
    std::chrono::milliseconds match_timeout{10000};
    /// The subjects a requesting participant is recognised as (IncomingRequest::subject), once
    /// per client when it is verified. Null: none (every request's subject is nullptr).
    std::shared_ptr<const SubjectDirectory> subjects;
    /// Requests of more serialized bytes than this (batches of about 100 lookups and more) are
    /// decoded on the decoder thread; smaller ones on the receive thread, without a hand-off.
    std::size_t inline_decode_bytes = 8 * 1024;
    /// Serialized bytes waiting for the decoder thread at most; a request that would have to wait
    /// beyond that is refused (counted in refused_requests; its client times out).
    std::size_t max_deferred_bytes = std::size_t{64} << 20;
    /// The decoder thread's nice value (0 to 19), as the server's workers: big requests yield the
    /// CPU to the receive thread.
    int decoder_nice = 10;
  };

  /// Called for each request of a verified client; the request is the handler's to keep.
  using RequestHandler = std::function<void(IncomingRequest&& request)>;
  /// Called on the owner thread when a client's reply reader has gone (or the client was
  /// evicted): whatever the server keeps for it (waits, queued work) should go too.
  using ClientGoneHandler = std::function<void(const Guid128& client)>;

  struct Counters {
    std::uint64_t clients = 0;            ///< with reply state now
    std::uint64_t reply_writers = 0;      ///< reply partitions in use (at most kReplyBuckets)
    std::uint64_t parked_replies = 0;     ///< waiting for their writer to match
    std::uint64_t unverified = 0;         ///< requests waiting for verification now
    std::uint64_t refused_requests = 0;   ///< unverified and expired, over the cap, or undecodable
    std::uint64_t dropped_replies = 0;    ///< client gone, parked too long, or over the cap
    std::uint64_t evicted_clients = 0;
    std::uint64_t read_in_place = 0;      ///< requests read from their bytes (RequestView), not deserialised
  };

  ServerChannel(dds_entity_t participant, Options options, RequestHandler on_request, ClientGoneHandler on_gone);
  ~ServerChannel();
  ServerChannel(const ServerChannel&) = delete;
  ServerChannel& operator=(const ServerChannel&) = delete;

  /// Sends the results of request `seq` to `client`: now if its writer has matched its reader,
  /// else parked until it has. Dropped (and counted) if the client is unknown or gone.
  void Reply(const Guid128& client, std::uint64_t seq, std::vector<core::ServiceResult> results);

  Counters counters() const;
  /// When the owner thread last went round its loop (at least every 50 ms while it runs): a
  /// liveness signal for health checks, read without a lock.
  Clock::time_point owner_heartbeat() const {
    return Clock::time_point(Clock::duration(owner_heartbeat_.load(std::memory_order_relaxed)));
  }

 private:
  struct ClientState;
  struct BucketWriter;
  struct Parked {
    std::uint64_t seq;
    std::vector<core::ServiceResult> results;
  };
  struct UnverifiedRequest {
    IncomingRequest request;
    std::array<std::uint8_t, 12> writer_prefix;
  };
  /// What the owner thread is asked to do. kMatched names a bucket's writer (client.lo = bucket).
  struct Command {
    enum class Kind { kCreateWriter, kMatched, kReaderGone, kVerify } kind;
    Guid128 client;
  };
  /// A reply reader seen on the builtin DCPSSubscription topic.
  struct KnownReader {
    dds_instance_handle_t handle = 0;
    bool in_own_partition = false;
  };

  static void OnRequestData(dds_entity_t reader, void* arg);
  static void OnSubscriptionData(dds_entity_t reader, void* arg);
  static void OnWriterMatched(dds_entity_t writer, dds_publication_matched_status_t status, void* arg);
  void TakeRequests(dds_entity_t reader);
  /// Queues a serialized request for the decoder thread if it is big, or if its writer already
  /// has requests queued there (order). Takes over the reference when it returns true; refuses
  /// (and releases) one that does not fit in max_deferred_bytes.
  bool Defer(ddsi_serdata* sample, const dds_sample_info_t& info);
  /// Deserialises one request sample and hands it on (HandleRequest). Does not release it.
  void Decode(ddsi_serdata* sample, const dds_sample_info_t& info, Clock::time_point received);
  void HandleRequest(const framegraph_wire_Request& sample, const dds_sample_info_t& info, Clock::time_point received);
  void DecoderLoop();
  void TakeSubscriptions(dds_entity_t reader);
  /// The GUID prefix of the writer of a request sample (cached by publication handle).
  bool WriterPrefix(dds_instance_handle_t publication, std::array<std::uint8_t, 12>* prefix);
  /// Admits `request` if its client is verified; parks or refuses it otherwise. Takes mutex_.
  /// `was_parked`: it comes out of unverified_ (the owner thread admitting what waited).
  void Admit(IncomingRequest&& request, const std::array<std::uint8_t, 12>& writer_prefix, bool was_parked = false);
  /// One parked request of `client` is admitted, refused or expired. Under mutex_.
  void Unpark(const Guid128& client);
  void Enqueue(Command command);

  // ---- owner thread ----
  void OwnerLoop();
  /// Makes sure the client's bucket has its writer, then checks the match.
  void CreateWriter(const Guid128& client);
  void CheckMatched(const Guid128& client);
  /// Every waiting client of `bucket` (its writer matched something new).
  void CheckBucket(std::uint32_t bucket);
  void RemoveClient(const Guid128& client, bool notify);
  void Housekeeping();
  /// Writes one reply through `writer`; false on a DDS error (logged).
  bool WriteReply(dds_entity_t writer, const Guid128& client, std::uint64_t seq,
                  const std::vector<core::ServiceResult>& results);

  const Options options_;
  RequestHandler on_request_;
  ClientGoneHandler on_gone_;
  dds_entity_t participant_;

  mutable std::mutex mutex_;  // guards everything down to the owner queue
  std::unordered_map<Guid128, std::shared_ptr<ClientState>, Guid128Hash> clients_;
  std::unordered_map<Guid128, KnownReader, Guid128Hash> readers_;        // reply readers by GUID
  std::unordered_map<dds_instance_handle_t, Guid128> reader_by_handle_;  // for disposals
  std::deque<UnverifiedRequest> unverified_;
  // Per client: its requests in unverified_ or being admitted from there by the owner thread.
  // While a client has any, its newer requests park behind them, so on_request_ sees every
  // client's requests in the order it sent them (a set, then the lookup that needs it).
  std::unordered_map<Guid128, std::size_t, Guid128Hash> parked_;
  std::unordered_map<dds_instance_handle_t, std::array<std::uint8_t, 12>> writer_prefixes_;
  std::uint64_t refused_ = 0;
  std::atomic<std::uint64_t> read_in_place_{0};  // outside mutex_: counted on the request path
  std::uint64_t dropped_replies_ = 0;
  std::uint64_t evicted_ = 0;
  std::uint64_t parked_count_ = 0;
  /// Reply writers by bucket; created by the owner thread (under mutex_ only to publish them),
  /// deleted by the destructor. Never shrinks while serving.
  std::array<std::shared_ptr<BucketWriter>, kReplyBuckets> writers_{};

  std::mutex queue_mutex_;  // guards the owner's command queue (never held during DDS calls)
  std::condition_variable queue_cv_;
  std::deque<Command> queue_;
  bool stopping_ = false;
  std::atomic<Clock::rep> owner_heartbeat_{Clock::now().time_since_epoch().count()};

  Entity request_topic_;
  Entity reply_topic_;
  Entity subscription_reader_;  // builtin DCPSSubscription
  Entity request_subscriber_;   // in this replica's ServerPartition
  Entity request_reader_;
  std::thread owner_;

  /// A request waiting for the decoder thread: a reference to Cyclone's serialized sample.
  struct Deferred {
    ddsi_serdata* sample;
    dds_sample_info_t info;
    std::size_t bytes;
    Clock::time_point received;  ///< when the listener took it
  };
  std::mutex decode_mutex_;  // guards the decoder's queue and its counts
  std::condition_variable decode_cv_;
  std::deque<Deferred> deferred_;
  /// Per writer (publication handle): its requests in deferred_ or being decoded.
  std::unordered_map<dds_instance_handle_t, std::size_t> deferred_by_writer_;
  std::size_t deferred_bytes_ = 0;
  bool decoder_stopping_ = false;
  std::thread decoder_;
};

}  // namespace framegraph::transport
