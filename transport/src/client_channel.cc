#include "framegraph/transport/client_channel.h"

#include <algorithm>
#include <cstring>
#include <thread>

#include "framegraph/transport/take.h"
#include "wire_view.h"
#include "framegraph/transport/topics.h"

namespace framegraph::transport {

/// One replica's request writer, in the replica's request partition.
struct ClientChannel::ServerWriter {
  Guid128 server;
  ClientChannel* channel = nullptr;
  /// The writer's matched readers, kept by its publication-matched listener. Connected() reads
  /// this rather than asking Cyclone: dds_get_publication_matched_status takes the writer's lock,
  /// which a write holds while it delivers to a reader in this process, and that delivery can run
  /// a server's listener, its inline reply, and the client's reply handler, which takes the call
  /// engine's lock. The engine asks Connected() under that lock, so asking Cyclone deadlocked a
  /// client and a server in one process (seen in CallEngineTest.HedgedCallsGiveBackEveryPlaceTheyTook).
  std::atomic<std::int32_t> matched{0};
  // Declaration order is destruction order reversed: the writer goes before its publisher, and
  // both before the fields above, which its listener reads until dds_delete has returned.
  Entity publisher;
  Entity writer;
};

ClientChannel::ClientChannel(dds_entity_t participant, SimpleReplyHandler on_reply, Handler on_matched)
    : ClientChannel(
          participant, [on_reply = std::move(on_reply)](const framegraph_wire_Reply& r, const Guid128&) { on_reply(r); },
          std::move(on_matched), {}) {}

ClientChannel::ClientChannel(dds_entity_t participant, ReplyHandler on_reply, Handler on_matched, Handler on_servers)
    : on_reply_(std::move(on_reply)),
      on_matched_(std::move(on_matched)),
      on_servers_(std::move(on_servers)),
      participant_(participant) {
  request_topic_ = CreateTopic(participant, &framegraph_wire_Request_desc, kRequestTopic);
  // A topic entity of our own for the reply reader: Cyclone's filter is per topic entity and
  // must be set before the reader exists. The filter keeps the replies for the other clients of
  // this client's bucket partition, and replies with made-up keys, out of the reader's cache,
  // where each key would stay an instance for as long as its writer lives. Without it (2026-12-18,
  // for a day) cost.sh's load clients took 153,270 replies of a bucket-mate.
  //
  // It judges a reply by its instance handle, not its content. A content filter made Cyclone
  // deserialise every reply once more into a scratch sample (~3,600 instructions per reply, an
  // eighth of the client's round trip); the sample info comes with the handle that Cyclone's
  // key map gave the reply's key, for free. A handle names one key for as long as any entity of
  // this process holds the key, and is never given to another key (Cyclone's handles are unique
  // 64-bit ids). Our reply instance holds our key while any server's writer is registered on it,
  // so our handle, once known, is accepted at the cost of one comparison; any other handle (another
  // key's, or ours made anew after all its writers went) is checked against what the key map holds
  // for our key (MatchesOurKey).
  reply_topic_ = CreateTopic(participant, &framegraph_wire_Reply_desc, kReplyTopic);
  dds_topic_filter filter{};
  filter.mode = DDS_TOPIC_FILTER_SAMPLEINFO_ARG;
  filter.f.sampleinfo_arg = &ClientChannel::Filter;
  filter.arg = this;
  CheckDds(dds_set_topic_filter_extended(reply_topic_.get(), &filter), "dds_set_topic_filter_extended");

  // The reply reader lives in this participant's reply partition (ServerChannel's comment). A
  // reader's GUID prefix is its participant's, so the partition named from the participant is
  // the one the server derives from our id.
  const std::string partition = ReplyPartition(EntityGuid(participant));
  subscriber_ = Entity(dds_create_subscriber(participant, Qos().Partition(partition.c_str()).get(), nullptr),
                       "dds_create_subscriber(reply)");
  // The entity through which the filter asks the key map for our key's handle
  // (dds_lookup_instance needs a reader or writer of the type, and locks it). Not the reply reader
  // itself: the filter runs under that reader's cache lock, and a take holds the reader's lock
  // while it waits for the cache lock, so locking the reply reader there could deadlock. No
  // thread ever holds this reader's lock while waiting for anything, and nothing is written in
  // its partition; a wildcard writer's samples pass the same filter, and KEEP_LAST 1 bounds them.
  key_subscriber_ = Entity(dds_create_subscriber(participant, Qos().Partition(kReplyKeyPartition).get(), nullptr),
                           "dds_create_subscriber(reply key)");
  key_reader_ = Entity(dds_create_reader(key_subscriber_.get(), reply_topic_.get(),
                                         std::move(Qos().BestEffort().Volatile().KeepLast(1)).get(), nullptr),
                       "dds_create_reader(reply key)");
  Listener listener(this);
  dds_lset_data_available_arg(listener.get(), &ClientChannel::OnReplyData, this, true);
  // The id is the reader's GUID, known only once it exists. Until key_ready_ is set the filter
  // accepts nothing, and no reply to us can exist before our first request anyway.
  reply_reader_ = Entity(dds_create_reader(subscriber_.get(), reply_topic_.get(), ReplyReaderQos().get(), listener.get()),
                         "dds_create_reader(reply)");
  id_ = EntityGuid(reply_reader_.get());
  key_sample_.client_hi = id_.hi;
  key_sample_.client_lo = id_.lo;
  key_ready_.store(true, std::memory_order_release);

  Listener discovery(this);
  dds_lset_data_available_arg(discovery.get(), &ClientChannel::OnSubscriptionData, this, true);
  subscription_reader_ =
      Entity(dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, discovery.get()),
             "dds_create_reader(DCPSSubscription)");
  // Readers discovered before the listener could see them.
  TakeSubscriptions(subscription_reader_.get());
}

ClientChannel::~ClientChannel() {
  // Readers first: dds_delete waits for a running listener, so none outlives what it uses.
  subscription_reader_.reset();
  reply_reader_.reset();
  key_reader_.reset();  // after the reply reader: its filter uses this one
  std::unique_lock lock(writers_mutex_);
  writers_.clear();
}

bool ClientChannel::Filter(const dds_sample_info_t* info, void* arg) {
  auto* self = static_cast<ClientChannel*>(arg);
  const dds_instance_handle_t handle = info->instance_handle;
  if (handle == DDS_HANDLE_NIL || !self->key_ready_.load(std::memory_order_acquire)) return false;
  if (handle == self->own_instance_.load(std::memory_order_relaxed)) return true;
  if (self->MatchesOurKey(handle)) {
    self->own_instance_.store(handle, std::memory_order_relaxed);
    return true;
  }
  // Another key. Its handle is not worth remembering: the key map forgets a key that no entity of
  // ours holds, so a refused key gets a new handle with each reply (one key-map lookup each: a
  // key-only serialisation and a hash lookup, not the content filter's whole deserialisation).
  self->refused_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

bool ClientChannel::MatchesOurKey(dds_instance_handle_t handle) const {
  // Cyclone gave the arriving reply's key a handle in its key map before calling the filter, so if
  // the reply is ours, our key has that handle now.
  return dds_lookup_instance(key_reader_.get(), &key_sample_) == handle;
}

void ClientChannel::OnReplyData(dds_entity_t reader, void* arg) {
  auto* self = static_cast<ClientChannel*>(arg);
  try {
    self->TakeReplies(reader);
  } catch (const std::exception& e) {
    Logger()->error("reply listener: {}", e.what());
  } catch (...) {
    Logger()->error("reply listener: unexpected exception");
  }
}

void ClientChannel::TakeReplies(dds_entity_t reader) {
  // Serialized (dds_takecdr), so that the usual reply is read in place (wire_view.h).
  constexpr std::uint32_t kBatch = 16;
  ddsi_serdata* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  for (;;) {
    const dds_return_t n = dds_takecdr(reader, samples, kBatch, infos, DDS_ANY_STATE);
    if (n <= 0) break;
    struct Release {  // every serdata, even if a handler throws
      ddsi_serdata** samples;
      dds_return_t n;
      ~Release() {
        for (dds_return_t i = 0; i < n; ++i) ddsi_serdata_unref(samples[i]);
      }
    } const release{samples, n};
    for (dds_return_t i = 0; i < n; ++i) {
      if (infos[i].valid_data) DecodeReply(samples[i], infos[i]);
    }
    if (static_cast<std::uint32_t>(n) < kBatch) break;
  }
}

void ClientChannel::DecodeReply(ddsi_serdata* sample, const dds_sample_info_t& info) {
  {
    const SerializedBytes bytes(sample);
    ReplyView view;
    if (view.Read(bytes.data(), bytes.size())) {
      read_in_place_.fetch_add(1, std::memory_order_relaxed);
      Deliver(view.reply(), info);
      return;
    }
  }
  if (!WithDeserialized<framegraph_wire_Reply>(sample, framegraph_wire_Reply_desc,
                                               [&](const framegraph_wire_Reply& reply) { Deliver(reply, info); })) {
    Logger()->warn("a reply could not be deserialised; dropped");
  }
}

void ClientChannel::Deliver(const framegraph_wire_Reply& reply, const dds_sample_info_t& info) {
  if (reply.client_hi != id_.hi || reply.client_lo != id_.lo) {
    foreign_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  replies_.fetch_add(1, std::memory_order_relaxed);
  try {
    on_reply_(reply, ReplySource(info.publication_handle));
  } catch (const std::exception& e) {
    Logger()->error("reply handler failed: {}", e.what());
  }
}

Guid128 ClientChannel::ReplySource(dds_instance_handle_t writer) {
  {
    std::lock_guard lock(sources_mutex_);
    if (auto it = sources_.find(writer); it != sources_.end()) return it->second;
  }
  // Not an entity operation: a look-up in the reader's matched set, once per reply writer.
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reply_reader_.get(), writer);
  if (ep == nullptr) return Guid128{};
  const Guid128 server = ParticipantOf(ToGuid128(ep->key));
  dds_builtintopic_free_endpoint(ep);
  std::lock_guard lock(sources_mutex_);
  // Bounded: a replica has at most kReplyBuckets reply writers; replicas come and go.
  if (sources_.size() >= 4 * kReplyBuckets) sources_.clear();
  sources_.emplace(writer, server);
  return server;
}

void ClientChannel::OnRequestMatched(dds_entity_t /*writer*/, dds_publication_matched_status_t status, void* arg) {
  auto* w = static_cast<ServerWriter*>(arg);
  w->matched.store(static_cast<std::int32_t>(status.current_count), std::memory_order_release);
  ClientChannel* self = w->channel;
  try {
    if (self->on_matched_) self->on_matched_();
  } catch (const std::exception& e) {
    Logger()->error("request-matched handler failed: {}", e.what());
  } catch (...) {
    Logger()->error("request-matched handler: unexpected exception");
  }
}

void ClientChannel::OnSubscriptionData(dds_entity_t reader, void* arg) {
  auto* self = static_cast<ClientChannel*>(arg);
  try {
    self->TakeSubscriptions(reader);
  } catch (const std::exception& e) {
    Logger()->error("subscription listener: {}", e.what());
  } catch (...) {
    Logger()->error("subscription listener: unexpected exception");
  }
}

void ClientChannel::TakeSubscriptions(dds_entity_t reader) {
  bool changed = false;
  TakeEachWithInfo<dds_builtintopic_endpoint_t>(
      reader,
      [this, &changed](const dds_builtintopic_endpoint_t& ep, const dds_sample_info_t& info) {
        const bool alive = info.instance_state == DDS_IST_ALIVE;
        if (ep.topic_name == nullptr || std::strcmp(ep.topic_name, kRequestTopic) != 0) return;
        std::lock_guard lock(discovered_mutex_);
        if (!alive) {
          changed |= discovered_.erase(info.instance_handle) != 0;
          return;
        }
        // A replica's request reader is in the partition named after its own participant; a
        // reader anywhere else (a tool, a spy in "*") is not a replica and gets no requests.
        const Guid128 server = ParticipantOf(ToGuid128(ep.key));
        const std::string own = ServerPartition(server);
        for (const std::string& name : PartitionsOf(ep.qos)) {
          if (name == own) {
            changed |= discovered_.emplace(info.instance_handle, Discovered{server, own}).second;
            return;
          }
        }
      },
      [this, &changed](const dds_sample_info_t& info) {
        std::lock_guard lock(discovered_mutex_);
        changed |= discovered_.erase(info.instance_handle) != 0;
      });
  if (changed && on_servers_) on_servers_();
}

std::vector<Guid128> ClientChannel::SyncServers() {
  std::lock_guard sync(sync_mutex_);
  std::vector<Discovered> wanted;
  {
    std::lock_guard lock(discovered_mutex_);
    for (const auto& entry : discovered_) {
      // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
      const Discovered& d = entry.second;
      if (std::none_of(wanted.begin(), wanted.end(), [&](const Discovered& w) { return w.server == d.server; })) {
        wanted.push_back(d);
      }
    }
  }
  const auto is_wanted = [&wanted](const Guid128& s) {
    return std::any_of(wanted.begin(), wanted.end(), [&](const Discovered& w) { return w.server == s; });
  };
  // Gone replicas: out of the table under the lock, deleted after it (here, never in a listener).
  std::vector<std::shared_ptr<ServerWriter>> gone;
  std::vector<Discovered> fresh;
  {
    std::unique_lock lock(writers_mutex_);
    for (auto it = writers_.begin(); it != writers_.end();) {
      if (is_wanted((*it)->server)) {
        ++it;
      } else {
        gone.push_back(std::move(*it));
        it = writers_.erase(it);
      }
    }
    for (const Discovered& d : wanted) {
      if (std::none_of(writers_.begin(), writers_.end(), [&](const auto& w) { return w->server == d.server; })) {
        fresh.push_back(d);
      }
    }
  }
  gone.clear();
  for (const Discovered& d : fresh) {
    auto w = std::make_shared<ServerWriter>();
    w->server = d.server;
    w->channel = this;
    try {
      w->publisher = Entity(dds_create_publisher(participant_, Qos().Partition(d.partition.c_str()).get(), nullptr),
                            "dds_create_publisher(request)");
      // The listener is given the ServerWriter, which outlives the writer (see its fields).
      Listener listener(w.get());
      dds_lset_publication_matched_arg(listener.get(), &ClientChannel::OnRequestMatched, w.get(), true);
      w->writer = Entity(dds_create_writer(w->publisher.get(), request_topic_.get(), RequestWriterQos().get(),
                                           listener.get()),
                         "dds_create_writer(request)");
    } catch (const std::exception& e) {
      Logger()->error("request writer for {}: {}", d.partition, e.what());
      continue;
    }
    std::unique_lock lock(writers_mutex_);
    writers_.push_back(std::move(w));
  }
  return Servers();
}

std::vector<Guid128> ClientChannel::Servers() const {
  std::shared_lock lock(writers_mutex_);
  std::vector<Guid128> out;
  out.reserve(writers_.size());
  for (const auto& w : writers_) out.push_back(w->server);
  return out;
}

bool ClientChannel::WriterMatched(const ServerWriter& w) { return w.matched.load(std::memory_order_acquire) > 0; }

bool ClientChannel::Connected() const {
  std::shared_lock lock(writers_mutex_);
  return std::any_of(writers_.begin(), writers_.end(), [](const auto& w) { return WriterMatched(*w); });
}

bool ClientChannel::Connected(const Guid128& server) const {
  std::shared_lock lock(writers_mutex_);
  for (const auto& w : writers_) {
    if (w->server == server) return WriterMatched(*w);
  }
  return false;
}

bool ClientChannel::WaitConnected(std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    SyncServers();
    if (Connected()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
}

ClientChannel::SendOutcome ClientChannel::TrySend(const Guid128& server, const framegraph_wire_Request& request) {
  // The shared lock is held across the write, so SyncServers cannot delete the writer meanwhile
  // (and the deletion never falls to this thread, which may be a Cyclone one).
  std::shared_lock lock(writers_mutex_);
  for (const auto& w : writers_) {
    if (w->server != server) continue;
    const dds_return_t rc = dds_write(w->writer.get(), &request);
    if (rc == DDS_RETCODE_TIMEOUT) return SendOutcome::kThrottled;
    CheckDds(rc, "dds_write(request)");
    return SendOutcome::kSent;
  }
  return SendOutcome::kNoSuchServer;
}

bool ClientChannel::TrySend(const framegraph_wire_Request& request) {
  Guid128 target;
  bool found = false;
  {
    std::shared_lock lock(writers_mutex_);
    for (const auto& w : writers_) {
      if (WriterMatched(*w)) {
        target = w->server;
        found = true;
        break;
      }
    }
  }
  return found && TrySend(target, request) == SendOutcome::kSent;
}

}  // namespace framegraph::transport
