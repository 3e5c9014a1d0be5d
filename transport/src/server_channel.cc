#include "framegraph/transport/server_channel.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <string>

#include "framegraph/transport/take.h"
#include "framegraph/transport/thread_priority.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"
#include "raw_sample_type.h"
#include "wire_view.h"

namespace framegraph::transport {
namespace {

using Prefix = std::array<std::uint8_t, 12>;

Prefix PrefixOf(const dds_guid_t& guid) {
  Prefix p;
  std::memcpy(p.data(), guid.v, p.size());
  return p;
}
Prefix PrefixOf(const Guid128& id) {
  Prefix p;
  for (int i = 0; i < 8; ++i) p[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(id.hi >> (56 - 8 * i));
  for (int i = 0; i < 4; ++i) p[static_cast<std::size_t>(8 + i)] = static_cast<std::uint8_t>(id.lo >> (56 - 8 * i));
  return p;
}

/// Whether the endpoint's QoS lists `partition` (the reply reader must be in its own partition).
bool HasPartition(const dds_qos_t* qos, const std::string& partition) {
  const std::vector<std::string> names = PartitionsOf(qos);
  return std::find(names.begin(), names.end(), partition) != names.end();
}

template <typename Fn>
void Guarded(const char* what, Fn&& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    Logger()->error("{}: {}", what, e.what());
  } catch (...) {
    Logger()->error("{}: unknown exception", what);
  }
}

}  // namespace

/// One reply partition's writer. The listener argument points at this object, which lives until
/// the destructor has deleted the writer.
struct ServerChannel::BucketWriter {
  ServerChannel* channel = nullptr;
  std::uint32_t bucket = 0;
  // Declaration order is destruction order reversed: the writer goes before its publisher.
  Entity publisher;
  Entity writer;
};

/// What the channel keeps per verified client (guarded by mutex_): no entity of its own.
struct ServerChannel::ClientState {
  Guid128 id;
  std::uint32_t bucket = 0;
  dds_instance_handle_t reader_handle = 0;  ///< the client's reply reader (builtin topic handle)
  const std::string* subject = nullptr;     ///< its participant's, if in Options::subjects
  bool ready = false;                       ///< its bucket's writer has matched its reader
  Clock::time_point since;
  Clock::time_point last_used;
  std::vector<Parked> parked;
};

ServerChannel::ServerChannel(dds_entity_t participant, Options options, RequestHandler on_request,
                             ClientGoneHandler on_gone)
    : options_(options), on_request_(std::move(on_request)), on_gone_(std::move(on_gone)), participant_(participant) {
  // Requests arrive raw (raw_sample_type.h): Cyclone's receive thread only gathers their bytes,
  // and Decode() checks them, inline for small requests, on the decoder thread for big ones.
  request_topic_ = Entity(CreateRawSampleTopic(participant, framegraph_wire_Request_desc, kRequestTopic),
                          "dds_create_topic_sertype(request)");
  reply_topic_ = CreateTopic(participant, &framegraph_wire_Reply_desc, kReplyTopic);
  owner_ = std::thread([this] { OwnerLoop(); });
  decoder_ = std::thread([this] { DecoderLoop(); });
  try {
    {
      Listener listener(this);
      dds_lset_data_available_arg(listener.get(), &ServerChannel::OnSubscriptionData, this, true);
      subscription_reader_ = Entity(
          dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, listener.get()),
          "dds_create_reader(DCPSSubscription)");
    }
    // Readers discovered before the listener could see them.
    TakeSubscriptions(subscription_reader_.get());
    // The request reader subscribes only in this replica's own partition (ServerPartition in
    // topics.h): a client addresses one replica, and the others never see its request.
    const std::string partition = ServerPartition(EntityGuid(participant));
    request_subscriber_ = Entity(dds_create_subscriber(participant, Qos().Partition(partition.c_str()).get(), nullptr),
                                 "dds_create_subscriber(request)");
    Listener listener(this);
    dds_lset_data_available_arg(listener.get(), &ServerChannel::OnRequestData, this, true);
    request_reader_ = Entity(
        dds_create_reader(request_subscriber_.get(), request_topic_.get(), RequestReaderQos().get(), listener.get()),
        "dds_create_reader(request)");
  } catch (...) {
    {
      std::lock_guard lock(queue_mutex_);
      stopping_ = true;
    }
    queue_cv_.notify_all();
    owner_.join();
    {
      std::lock_guard lock(decode_mutex_);
      decoder_stopping_ = true;
    }
    decode_cv_.notify_all();
    decoder_.join();
    throw;
  }
}

ServerChannel::~ServerChannel() {
  // Readers first: dds_delete waits for a running listener, so none outlives what it uses.
  request_reader_.reset();
  subscription_reader_.reset();
  // No listener adds to the decoder's queue now; what it still holds is dropped.
  {
    std::lock_guard lock(decode_mutex_);
    decoder_stopping_ = true;
  }
  decode_cv_.notify_all();
  if (decoder_.joinable()) decoder_.join();
  for (const Deferred& d : deferred_) ddsi_serdata_unref(d.sample);
  deferred_.clear();
  {
    std::lock_guard lock(queue_mutex_);
    stopping_ = true;
  }
  queue_cv_.notify_all();
  if (owner_.joinable()) owner_.join();
  // The reply writers are deleted here, on the destroying thread and helpers of its own (never a
  // listener). dds_delete of a writer blocks while Cyclone lets it linger (up to
  // Internal/WriterLingerDuration, 1 s by default) for readers that have not acknowledged: a client
  // killed with -9 stays matched until its lease expires. In parallel, shutdown takes about one
  // linger however many buckets are in use.
  {
    std::lock_guard lock(mutex_);
    clients_.clear();
  }
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> deleters;
  for (int t = 0; t < 16; ++t) {
    deleters.emplace_back([this, &next] {
      for (std::size_t i = next.fetch_add(1); i < writers_.size(); i = next.fetch_add(1)) writers_[i].reset();
    });
  }
  for (auto& t : deleters) t.join();
}

// ---- listeners (record and enqueue only) ----------------------------------------------------
void ServerChannel::OnRequestData(dds_entity_t reader, void* arg) {
  auto* self = static_cast<ServerChannel*>(arg);
  Guarded("request listener", [&] { self->TakeRequests(reader); });
}

void ServerChannel::OnSubscriptionData(dds_entity_t reader, void* arg) {
  auto* self = static_cast<ServerChannel*>(arg);
  Guarded("subscription listener", [&] { self->TakeSubscriptions(reader); });
}

void ServerChannel::OnWriterMatched(dds_entity_t, dds_publication_matched_status_t, void* arg) {
  const auto* bucket = static_cast<const BucketWriter*>(arg);
  Guarded("reply writer listener",
          [&] { bucket->channel->Enqueue(Command{Command::Kind::kMatched, Guid128{0, bucket->bucket}}); });
}

void ServerChannel::TakeRequests(dds_entity_t reader) {
  // Serialized (dds_takecdr): deserialising is the big part of a big request's cost, and it is
  // done here only for small ones (the class comment says why).
  constexpr std::uint32_t kBatch = 16;
  ddsi_serdata* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  for (;;) {
    const dds_return_t n = dds_takecdr(reader, samples, kBatch, infos, DDS_ANY_STATE);
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) {
        ddsi_serdata_unref(samples[i]);
      } else if (!Defer(samples[i], infos[i])) {  // Defer keeps (or releases) what it takes
        Guarded("request listener", [&] { Decode(samples[i], infos[i], Clock::now()); });
        ddsi_serdata_unref(samples[i]);
      }
    }
    if (static_cast<std::uint32_t>(n) < kBatch) break;
  }
}

bool ServerChannel::Defer(ddsi_serdata* sample, const dds_sample_info_t& info) {
  const std::size_t bytes = ddsi_serdata_size(sample);
  {
    std::lock_guard lock(decode_mutex_);
    const bool behind_its_writer = deferred_by_writer_.contains(info.publication_handle);
    if (bytes <= options_.inline_decode_bytes && !behind_its_writer) return false;
    if (deferred_bytes_ + bytes <= options_.max_deferred_bytes) {
      deferred_.push_back(Deferred{sample, info, bytes, Clock::now()});
      deferred_bytes_ += bytes;
      ++deferred_by_writer_[info.publication_handle];
      decode_cv_.notify_one();
      return true;
    }
  }
  // Over the bound: refused, as a request over max_unverified_requests is (its client times out).
  ddsi_serdata_unref(sample);
  std::lock_guard lock(mutex_);
  ++refused_;
  return true;
}

void ServerChannel::Decode(ddsi_serdata* sample, const dds_sample_info_t& info, Clock::time_point received) {
  // The check Cyclone's own sertype would have made on arrival, made here, on this thread.
  if (!ValidateRawSample(sample)) {
    std::lock_guard lock(mutex_);
    ++refused_;
    return;
  }
  {
    // Lookups and can_transforms straight from the bytes (wire_view.h); the rest below.
    const SerializedBytes bytes(sample);
    RequestView view;
    if (view.Read(bytes.data(), bytes.size())) {
      read_in_place_.fetch_add(1, std::memory_order_relaxed);
      HandleRequest(view.request(), info, received);
      return;
    }
  }
  if (!WithDeserialized<framegraph_wire_Request>(
          sample, framegraph_wire_Request_desc,
          [&](const framegraph_wire_Request& request) { HandleRequest(request, info, received); })) {
    std::lock_guard lock(mutex_);
    ++refused_;
  }
}

void ServerChannel::DecoderLoop() {
  if (!SetThisThreadNice(options_.decoder_nice)) Logger()->debug("request decoder: setpriority failed");
  std::unique_lock lock(decode_mutex_);
  for (;;) {
    decode_cv_.wait(lock, [this] { return decoder_stopping_ || !deferred_.empty(); });
    if (decoder_stopping_) return;
    const Deferred d = deferred_.front();
    deferred_.pop_front();
    deferred_bytes_ -= d.bytes;
    lock.unlock();
    Guarded("request decoder", [&] { Decode(d.sample, d.info, d.received); });
    ddsi_serdata_unref(d.sample);
    lock.lock();
    // Only now, after the handler has it: the writer's next request may then be decoded inline.
    auto it = deferred_by_writer_.find(d.info.publication_handle);
    if (it != deferred_by_writer_.end() && --it->second == 0) deferred_by_writer_.erase(it);
  }
}

void ServerChannel::HandleRequest(const framegraph_wire_Request& sample, const dds_sample_info_t& info,
                                  Clock::time_point received) {
  IncomingRequest request;
  request.client = Guid128{sample.header.client_hi, sample.header.client_lo};
  request.seq = sample.header.seq;
  request.received = received;
  request.declared_ops = sample.ops._length;
  Prefix writer_prefix;
  if (!WriterPrefix(info.publication_handle, &writer_prefix)) {
    std::lock_guard lock(mutex_);
    ++refused_;
    return;
  }
  if (request.declared_ops >= 1 && request.declared_ops <= kMaxBatchOps) {
    request.ops.reserve(request.declared_ops);
    for (std::uint32_t i = 0; i < request.declared_ops; ++i) request.ops.push_back(FromWire(sample.ops._buffer[i]));
  }
  Admit(std::move(request), writer_prefix);
}

bool ServerChannel::WriterPrefix(dds_instance_handle_t publication, Prefix* prefix) {
  {
    std::lock_guard lock(mutex_);
    auto it = writer_prefixes_.find(publication);
    if (it != writer_prefixes_.end()) {
      *prefix = it->second;
      return true;
    }
  }
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(request_reader_.get(), publication);
  if (ep == nullptr) return false;
  *prefix = PrefixOf(ep->key);
  dds_builtintopic_free_endpoint(ep);
  std::lock_guard lock(mutex_);
  // Bounded: writers come and go; refilling a cleared cache costs one lookup per writer.
  if (writer_prefixes_.size() >= 4 * options_.max_clients) writer_prefixes_.clear();
  writer_prefixes_.emplace(publication, *prefix);
  return true;
}

void ServerChannel::Admit(IncomingRequest&& request, const Prefix& writer_prefix, bool was_parked) {
  const Guid128 client = request.client;
  bool run = false;
  bool verify = false;
  {
    std::lock_guard lock(mutex_);
    // A client id is its reply reader's GUID, so its prefix is the writing participant's. Anything
    // else is another participant's id (or made up): never served.
    if (PrefixOf(client) != writer_prefix) {
      ++refused_;
      if (was_parked) Unpark(client);
      return;
    }
    const auto now = Clock::now();
    if (!was_parked && parked_.contains(client)) {
      // Older requests of this client are parked, or being admitted on the owner thread: this
      // one waits behind them (and asks the owner thread to look again).
      if (unverified_.size() >= options_.max_unverified_requests) {
        ++refused_;
        return;
      }
      unverified_.push_back(UnverifiedRequest{std::move(request), writer_prefix});
      ++parked_[client];
      verify = true;
    } else if (auto it = clients_.find(client); it != clients_.end()) {
      it->second->last_used = now;
      request.subject = it->second->subject;
      run = true;
    } else if (auto r = readers_.find(client); r != readers_.end() && r->second.in_own_partition) {
      auto state = std::make_shared<ClientState>();
      state->id = client;
      state->bucket = ReplyBucket(client);
      state->reader_handle = r->second.handle;
      // Once per client: its id has the writer's GUID prefix (checked above), which under DDS
      // Security starts with its authenticated subject's hash.
      state->subject = options_.subjects ? options_.subjects->Find(client) : nullptr;
      request.subject = state->subject;
      state->since = state->last_used = now;
      clients_.emplace(client, std::move(state));
      Enqueue(Command{Command::Kind::kCreateWriter, client});
      run = true;
    } else if (was_parked) {
      // Its reader went again before it was admitted: back in line (it keeps its count).
      unverified_.push_back(UnverifiedRequest{std::move(request), writer_prefix});
    } else if (unverified_.size() >= options_.max_unverified_requests) {
      ++refused_;
    } else {
      // Most likely its reply reader's discovery is still on its way: wait for it, bounded.
      unverified_.push_back(UnverifiedRequest{std::move(request), writer_prefix});
      ++parked_[client];
    }
  }
  if (verify) Enqueue(Command{Command::Kind::kVerify, client});
  if (!run) return;
  on_request_(std::move(request));
  if (was_parked) {
    std::lock_guard lock(mutex_);
    Unpark(client);
  }
}

void ServerChannel::Unpark(const Guid128& client) {
  if (auto it = parked_.find(client); it != parked_.end() && --it->second == 0) parked_.erase(it);
}

void ServerChannel::TakeSubscriptions(dds_entity_t reader) {
  TakeEachWithInfo<dds_builtintopic_endpoint_t>(
      reader,
      [this](const dds_builtintopic_endpoint_t& ep, const dds_sample_info_t& info) {
        const bool alive = info.instance_state == DDS_IST_ALIVE;
        const bool reply_reader = ep.topic_name != nullptr && std::strcmp(ep.topic_name, kReplyTopic) == 0;
        if (!reply_reader) return;
        const Guid128 id = ToGuid128(ep.key);
        std::lock_guard lock(mutex_);
        if (!alive) {
          readers_.erase(id);
          reader_by_handle_.erase(info.instance_handle);
          if (clients_.count(id) != 0) Enqueue(Command{Command::Kind::kReaderGone, id});
          return;
        }
        readers_[id] = KnownReader{info.instance_handle, HasPartition(ep.qos, ReplyPartition(id))};
        reader_by_handle_[info.instance_handle] = id;
        Enqueue(Command{Command::Kind::kVerify, id});
      },
      [this](const dds_sample_info_t& info) {
        // A disposal or unregistration: the reader is gone.
        std::lock_guard lock(mutex_);
        auto it = reader_by_handle_.find(info.instance_handle);
        if (it == reader_by_handle_.end()) return;
        const Guid128 id = it->second;
        reader_by_handle_.erase(it);
        readers_.erase(id);
        if (clients_.count(id) != 0) Enqueue(Command{Command::Kind::kReaderGone, id});
      });
}

void ServerChannel::Enqueue(Command command) {
  {
    std::lock_guard lock(queue_mutex_);
    queue_.push_back(command);
  }
  queue_cv_.notify_one();
}

// ---- replies --------------------------------------------------------------------------------
void ServerChannel::Reply(const Guid128& client, std::uint64_t seq, std::vector<core::ServiceResult> results) {
  dds_entity_t writer = 0;
  {
    std::lock_guard lock(mutex_);
    auto it = clients_.find(client);
    if (it == clients_.end()) {
      ++dropped_replies_;  // gone (or never verified): nothing is created for it
      return;
    }
    ClientState& state = *it->second;
    if (!state.ready) {
      if (state.parked.size() >= options_.max_parked_replies_per_client) {
        ++dropped_replies_;
      } else {
        state.parked.push_back(Parked{seq, std::move(results)});
        ++parked_count_;
      }
      return;
    }
    // Bucket writers are never deleted while the channel serves: the handle stays valid.
    writer = writers_[state.bucket]->writer.get();
  }
  WriteReply(writer, client, seq, results);
}

bool ServerChannel::WriteReply(dds_entity_t writer, const Guid128& client, std::uint64_t seq,
                               const std::vector<core::ServiceResult>& results) {
  const WireReply wire(client, seq, results);
  const dds_return_t rc = dds_write(writer, &wire.get());
  if (rc < 0) {
    Logger()->warn("dds_write(reply) failed: {}", dds_strretcode(rc));
    std::lock_guard lock(mutex_);
    ++dropped_replies_;
    return false;
  }
  return true;
}

ServerChannel::Counters ServerChannel::counters() const {
  std::lock_guard lock(mutex_);
  Counters c;
  c.clients = clients_.size();
  for (const auto& w : writers_) c.reply_writers += w ? 1u : 0u;
  c.parked_replies = parked_count_;
  c.unverified = unverified_.size();
  c.refused_requests = refused_;
  c.dropped_replies = dropped_replies_;
  c.evicted_clients = evicted_;
  c.read_in_place = read_in_place_.load(std::memory_order_relaxed);
  return c;
}

// ---- owner thread: the only place reply writers are created and deleted ----------------------
void ServerChannel::OwnerLoop() {
  constexpr auto kHousekeepingPeriod = std::chrono::milliseconds(50);
  auto next_housekeeping = Clock::now() + kHousekeepingPeriod;
  for (;;) {
    owner_heartbeat_.store(Clock::now().time_since_epoch().count(), std::memory_order_relaxed);
    std::deque<Command> commands;
    {
      std::unique_lock lock(queue_mutex_);
      queue_cv_.wait_until(lock, next_housekeeping, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      commands.swap(queue_);
    }
    for (const Command& c : commands) {
      Guarded("reply channel", [&] {
        switch (c.kind) {
          case Command::Kind::kCreateWriter: CreateWriter(c.client); break;
          case Command::Kind::kMatched: CheckBucket(static_cast<std::uint32_t>(c.client.lo)); break;
          case Command::Kind::kReaderGone: RemoveClient(c.client, true); break;
          case Command::Kind::kVerify: {
            // Admit what waited for this reader (Admit creates the state on the first one).
            std::vector<UnverifiedRequest> ready;
            {
              std::lock_guard lock(mutex_);
              for (auto it = unverified_.begin(); it != unverified_.end();) {
                if (it->request.client == c.client) {
                  ready.push_back(std::move(*it));
                  it = unverified_.erase(it);
                } else {
                  ++it;
                }
              }
            }
            // In the order they came; the client's newer requests park behind these meanwhile.
            for (auto& u : ready) Admit(std::move(u.request), u.writer_prefix, /*was_parked=*/true);
            // A known client whose reader came back (or changed) may now match.
            CheckMatched(c.client);
            break;
          }
        }
      });
    }
    if (Clock::now() >= next_housekeeping) {
      Guarded("reply channel housekeeping", [&] { Housekeeping(); });
      next_housekeeping = Clock::now() + kHousekeepingPeriod;
    }
  }
}

void ServerChannel::CreateWriter(const Guid128& client) {
  std::vector<Guid128> evict;
  std::uint32_t bucket = 0;
  bool have_writer = false;
  {
    std::lock_guard lock(mutex_);
    auto it = clients_.find(client);
    if (it == clients_.end()) return;
    bucket = it->second->bucket;
    have_writer = writers_[bucket] != nullptr;
    // Over the cap: the least recently used clients with nothing parked make room.
    if (clients_.size() > options_.max_clients) {
      std::vector<std::pair<Clock::time_point, Guid128>> idle;
      for (const auto& [id, s] : clients_) {
        if (id != client && s->ready && s->parked.empty()) idle.emplace_back(s->last_used, id);
      }
      const std::size_t excess = clients_.size() - options_.max_clients;
      const std::size_t n = std::min(excess, idle.size());
      std::partial_sort(idle.begin(), idle.begin() + static_cast<std::ptrdiff_t>(n), idle.end(),
                        [](const auto& a, const auto& b) { return a.first < b.first; });
      for (std::size_t i = 0; i < n; ++i) evict.push_back(idle[i].second);
      evicted_ += n;
    }
  }
  for (const Guid128& id : evict) RemoveClient(id, true);
  {
    std::lock_guard lock(mutex_);
    if (clients_.size() > options_.max_clients) {
      // Nobody could make room: this client is refused rather than exceeding the cap.
      if (auto it = clients_.find(client); it != clients_.end()) {
        dropped_replies_ += it->second->parked.size();
        parked_count_ -= it->second->parked.size();
        clients_.erase(it);
      }
      ++refused_;
      Logger()->warn("client {} refused: {} clients with replies in flight (maxClients)", ToString(client),
                     options_.max_clients);
      return;
    }
  }
  if (!have_writer) {
    auto w = std::make_shared<BucketWriter>();
    w->channel = this;
    w->bucket = bucket;
    try {
      const std::string partition = ReplyPartition(client);
      w->publisher = Entity(dds_create_publisher(participant_, Qos().Partition(partition.c_str()).get(), nullptr),
                            "dds_create_publisher(reply)");
      Listener listener(w.get());
      dds_lset_publication_matched_arg(listener.get(), &ServerChannel::OnWriterMatched, w.get(), true);
      w->writer = Entity(
          dds_create_writer(w->publisher.get(), reply_topic_.get(), ReplyWriterQos().get(), listener.get()),
          "dds_create_writer(reply)");
    } catch (const DdsError& e) {
      Logger()->error("reply writer for partition {}: {}", ReplyPartition(client), e.what());
      RemoveClient(client, true);
      return;
    }
    std::lock_guard lock(mutex_);
    writers_[bucket] = std::move(w);
  }
  CheckMatched(client);
}

void ServerChannel::CheckMatched(const Guid128& client) {
  dds_entity_t writer = 0;
  dds_instance_handle_t reader = 0;
  {
    std::lock_guard lock(mutex_);
    auto it = clients_.find(client);
    if (it == clients_.end() || it->second->ready || !writers_[it->second->bucket]) return;
    ClientState& state = *it->second;
    writer = writers_[state.bucket]->writer.get();
    // The reader may have been rediscovered under a new handle.
    if (auto r = readers_.find(client); r != readers_.end()) state.reader_handle = r->second.handle;
    reader = state.reader_handle;
  }
  // By handle: one lookup however many other readers (the bucket's other clients, wildcard "*"
  // tools) the writer has matched.
  dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(writer, reader);
  if (ep == nullptr) return;
  dds_builtintopic_free_endpoint(ep);
  // Flushed before `ready` is set, and again until nothing more was parked meanwhile: a reply
  // written directly (Reply, once ready) must never overtake one still parked, so the client gets
  // its replies in the order the server produced them.
  for (;;) {
    std::vector<Parked> parked;
    {
      std::lock_guard lock(mutex_);
      auto it = clients_.find(client);
      if (it == clients_.end()) return;
      if (it->second->parked.empty()) {
        it->second->ready = true;
        return;
      }
      parked.swap(it->second->parked);
      parked_count_ -= parked.size();
    }
    for (const Parked& p : parked) WriteReply(writer, client, p.seq, p.results);
  }
}

void ServerChannel::CheckBucket(std::uint32_t bucket) {
  std::vector<Guid128> waiting;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, s] : clients_) {
      if (!s->ready && s->bucket == bucket) waiting.push_back(id);
    }
  }
  for (const Guid128& id : waiting) CheckMatched(id);
}

void ServerChannel::RemoveClient(const Guid128& client, bool notify) {
  std::shared_ptr<ClientState> state;
  dds_entity_t writer = 0;
  {
    std::lock_guard lock(mutex_);
    auto it = clients_.find(client);
    if (it == clients_.end()) return;
    state = std::move(it->second);
    clients_.erase(it);
    dropped_replies_ += state->parked.size();
    parked_count_ -= state->parked.size();
    state->parked.clear();
    // The client's request writer is (or will be) gone with it: forget its cached prefix.
    const Prefix gone = PrefixOf(client);
    std::erase_if(writer_prefixes_, [&gone](const auto& entry) { return entry.second == gone; });
    if (writers_[state->bucket]) writer = writers_[state->bucket]->writer.get();
  }
  // Replies are keyed by client id, so the bucket's writer holds an instance per client it ever
  // answered: unregister the departed client's, or every client that came and went would stay in
  // the writer's instance table for the server's life (measured: ~14 kB per client process).
  if (writer != 0) {
    framegraph_wire_Reply key{};
    key.client_hi = client.hi;
    key.client_lo = client.lo;
    const dds_return_t rc = dds_unregister_instance(writer, &key);
    if (rc < 0 && rc != DDS_RETCODE_PRECONDITION_NOT_MET && rc != DDS_RETCODE_BAD_PARAMETER) {
      Logger()->debug("dds_unregister_instance(reply of {}): {}", ToString(client), dds_strretcode(rc));
    }
  }
  if (notify && on_gone_) on_gone_(client);
}

void ServerChannel::Housekeeping() {
  const auto now = Clock::now();
  std::vector<Guid128> unmatched_too_long;
  std::vector<Guid128> waiting_for_match;
  {
    std::lock_guard lock(mutex_);
    const auto verify_cutoff = now - options_.verify_timeout;
    std::erase_if(unverified_, [&](const UnverifiedRequest& u) {
      if (u.request.received >= verify_cutoff) return false;
      ++refused_;
      Unpark(u.request.client);
      return true;
    });
    const auto match_cutoff = now - options_.match_timeout;
    for (const auto& [id, s] : clients_) {
      if (s->ready) continue;
      if (s->since < match_cutoff) {
        unmatched_too_long.push_back(id);
      } else {
        waiting_for_match.push_back(id);  // in case a matched event raced with its creation
      }
    }
  }
  for (const Guid128& id : waiting_for_match) CheckMatched(id);
  for (const Guid128& id : unmatched_too_long) {
    Logger()->warn("client {}: its reply reader never matched within {} ms; its replies are dropped",
                   ToString(id), options_.match_timeout.count());
    RemoveClient(id, true);
  }
}

}  // namespace framegraph::transport
