#include "framegraph/transport/channel.h"

#include <algorithm>
#include <cstdio>
#include <thread>

#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"

namespace framegraph::transport {

// ---------------------------------------------------------------------------------------------
ServerChannel::ServerChannel(dds_entity_t participant, RequestHandler handler, Dispatch dispatch)
    : handler_(std::move(handler)), participant_(participant) {
  request_topic_ = CreateTopic(participant, &framegraph_wire_Request_desc, kRequestTopic);
  reply_topic_ = CreateTopic(participant, &framegraph_wire_Reply_desc, kReplyTopic);

  if (dispatch == Dispatch::kListener) {
    Listener reader_listener(this);
    dds_lset_data_available_arg(reader_listener.get(), &ServerChannel::OnRequestData, this, true);
    request_reader_ = Entity(
        dds_create_reader(participant, request_topic_.get(), RequestReaderQos().get(), reader_listener.get()),
        "dds_create_reader(request)");
    return;
  }
  request_reader_ = Entity(dds_create_reader(participant, request_topic_.get(), RequestReaderQos().get(), nullptr),
                           "dds_create_reader(request)");
  waitset_ = Entity(dds_create_waitset(participant), "dds_create_waitset");
  guard_ = Entity(dds_create_guardcondition(participant), "dds_create_guardcondition");
  CheckDds(dds_set_status_mask(request_reader_.get(), DDS_DATA_AVAILABLE_STATUS), "dds_set_status_mask");
  CheckDds(dds_waitset_attach(waitset_.get(), request_reader_.get(), 1), "dds_waitset_attach(reader)");
  CheckDds(dds_waitset_attach(waitset_.get(), guard_.get(), 0), "dds_waitset_attach(guard)");
  waitset_thread_ = std::thread([this] { WaitSetLoop(); });
}

void ServerChannel::WaitSetLoop() {
  while (!stopping_.load()) {
    dds_attach_t triggered[2];
    const dds_return_t n = dds_waitset_wait(waitset_.get(), triggered, 2, DDS_SECS(1));
    if (n < 0) break;
    if (stopping_.load()) break;
    TakeAndHandle(request_reader_.get());
  }
}

ServerChannel::~ServerChannel() {
  if (waitset_thread_.joinable()) {
    stopping_.store(true);
    dds_set_guardcondition(guard_.get(), true);
    waitset_thread_.join();
  }
  // Readers first: dds_delete waits for a running listener, so no callback outlives handler_.
  request_reader_.reset();
  std::unordered_map<Guid128, std::shared_ptr<ClientWriter>, Guid128Hash> writers;
  {
    std::lock_guard lock(mutex_);
    writers.swap(writers_);
  }
  writers.clear();
}

void ServerChannel::OnRequestData(dds_entity_t reader, void* arg) {
  static_cast<ServerChannel*>(arg)->TakeAndHandle(reader);
}

void ServerChannel::TakeAndHandle(dds_entity_t reader) {
  try {
    TakeEach<framegraph_wire_Request>(reader, [this](const framegraph_wire_Request& request) {
      try {
        handler_(request);
      } catch (const std::exception& e) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        Logger()->error("request handler failed: {}", e.what());
      }
    });
  } catch (const std::exception& e) {
    Logger()->error("request listener: {}", e.what());
  } catch (...) {
    Logger()->error("request listener: unknown exception");
  }
}

void ServerChannel::OnReplyMatched(dds_entity_t writer, dds_publication_matched_status_t status, void* arg) {
  auto* self = static_cast<ServerChannel*>(arg);
  try {
    if (status.current_count == 0 && status.total_count > 0) {
      // The client's reader went away: forget it; RetryParked deletes the writer (an entity may
      // not be deleted from its own listener).
      std::lock_guard lock(self->mutex_);
      for (const auto& [client, w] : self->writers_) {
        if (w->writer.get() != writer) continue;
        self->matched_.erase(client);
        self->unmatched_.push_back(client);
        break;
      }
      return;
    }
    self->RefreshMatched();
  } catch (const std::exception& e) {
    Logger()->error("reply matched listener: {}", e.what());
  } catch (...) {
    Logger()->error("reply matched listener: unknown exception");
  }
}

void ServerChannel::EnsureWriter(const Guid128& client) {
  {
    std::lock_guard lock(mutex_);
    if (writers_.count(client) != 0) return;
  }
  // Created without the lock: the matched listener may run inside dds_create_writer.
  auto w = std::make_shared<ClientWriter>();
  const std::string partition = ReplyPartition(client);
  w->publisher = Entity(dds_create_publisher(participant_, Qos().Partition(partition.c_str()).get(), nullptr),
                        "dds_create_publisher(reply)");
  Listener writer_listener(this);
  dds_lset_publication_matched_arg(writer_listener.get(), &ServerChannel::OnReplyMatched, this, true);
  w->writer = Entity(dds_create_writer(w->publisher.get(), reply_topic_.get(), ReplyWriterQos().get(), writer_listener.get()),
                     "dds_create_writer(reply)");
  std::shared_ptr<ClientWriter> loser;
  {
    std::lock_guard lock(mutex_);
    auto [it, inserted] = writers_.emplace(client, w);
    if (!inserted) loser = std::move(w);  // another thread made one first; delete ours unlocked
  }
}

void ServerChannel::RefreshMatched() {
  // Clients with parked replies and their writers (only those can become deliverable).
  std::vector<std::pair<Guid128, std::shared_ptr<ClientWriter>>> candidates;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [client, sends] : parked_) {
      auto it = writers_.find(client);
      if (it != writers_.end()) candidates.emplace_back(client, it->second);
    }
  }
  std::vector<Guid128> now;
  dds_instance_handle_t handles[8];
  for (const auto& [client, w] : candidates) {
    const dds_return_t n = dds_get_matched_subscriptions(w->writer.get(), handles, 8);
    for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 8); ++i) {
      dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(w->writer.get(), handles[i]);
      if (ep == nullptr) continue;
      const bool is_client = ToGuid128(ep->key) == client;
      dds_builtintopic_free_endpoint(ep);
      if (is_client) {
        now.push_back(client);
        break;
      }
    }
  }
  std::vector<Parked> ready;
  {
    std::lock_guard lock(mutex_);
    for (const Guid128& g : now) {
      matched_.insert(g);
      auto it = parked_.find(g);
      if (it == parked_.end()) continue;
      for (auto& p : it->second) ready.push_back(std::move(p));
      parked_count_ -= it->second.size();
      parked_.erase(it);
    }
  }
  for (auto& p : ready) p.send();
}

void ServerChannel::RetryParked() {
  std::vector<std::shared_ptr<ClientWriter>> stale;
  {
    std::lock_guard lock(mutex_);
    for (const Guid128& client : unmatched_) {
      auto it = writers_.find(client);
      if (it == writers_.end() || matched_.count(client) != 0) continue;
      stale.push_back(std::move(it->second));
      writers_.erase(it);
    }
    unmatched_.clear();
  }
  stale.clear();  // dds_delete, outside the lock and outside any of their listeners
  {
    std::lock_guard lock(mutex_);
    if (parked_count_ == 0) return;
  }
  RefreshMatched();
}

bool ServerChannel::Write(const framegraph_wire_Reply& reply) {
  std::shared_ptr<ClientWriter> w;
  {
    std::lock_guard lock(mutex_);
    auto it = writers_.find(Guid128{reply.client_hi, reply.client_lo});
    if (it != writers_.end()) w = it->second;
  }
  if (!w) {
    Logger()->warn("reply to a client without a reply writer dropped");
    return false;
  }
  const dds_return_t rc = dds_write(w->writer.get(), &reply);
  if (rc < 0) {
    Logger()->warn("dds_write(reply) failed: {}", dds_strretcode(rc));
    return false;
  }
  return true;
}

std::size_t ServerChannel::ExpireParked(Clock::duration max_age) {
  const auto cutoff = Clock::now() - max_age;
  std::size_t dropped = 0;
  std::lock_guard lock(mutex_);
  for (auto it = parked_.begin(); it != parked_.end();) {
    auto& v = it->second;
    const auto before = v.size();
    std::erase_if(v, [&](const Parked& p) { return p.since < cutoff; });
    dropped += before - v.size();
    if (v.empty()) {
      it = parked_.erase(it);
    } else {
      ++it;
    }
  }
  parked_count_ -= dropped;
  return dropped;
}

std::size_t ServerChannel::parked() const {
  std::lock_guard lock(mutex_);
  return parked_count_;
}

std::size_t ServerChannel::matched_clients() const {
  std::lock_guard lock(mutex_);
  return matched_.size();
}

// ---------------------------------------------------------------------------------------------
std::string ReplyPartition(const Guid128& client) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "framegraph.reply.%016llx%08llx", static_cast<unsigned long long>(client.hi),
                static_cast<unsigned long long>(client.lo >> 32));
  return buf;
}

ClientChannel::ClientChannel(dds_entity_t participant, ReplyHandler on_reply) : on_reply_(std::move(on_reply)) {
  request_topic_ = CreateTopic(participant, &framegraph_wire_Request_desc, kRequestTopic);
  // A topic entity of our own for the reply reader: Cyclone's filter is per topic entity and
  // must be set before the reader exists.
  reply_topic_ = CreateTopic(participant, &framegraph_wire_Reply_desc, kReplyTopic);
  dds_topic_filter filter{};
  filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
  filter.f.sample_arg = &ClientChannel::Filter;
  filter.arg = this;
  CheckDds(dds_set_topic_filter_extended(reply_topic_.get(), &filter), "dds_set_topic_filter_extended");

  request_writer_ = Entity(dds_create_writer(participant, request_topic_.get(), RequestWriterQos().get(), nullptr),
                           "dds_create_writer(request)");
  // The reply reader lives in this participant's reply partition (ServerChannel's comment). A
  // reader's GUID prefix is its participant's, so the partition named from the participant is
  // the one the server derives from our id.
  const std::string partition = ReplyPartition(EntityGuid(participant));
  subscriber_ = Entity(dds_create_subscriber(participant, Qos().Partition(partition.c_str()).get(), nullptr),
                       "dds_create_subscriber(reply)");
  Listener listener(this);
  dds_lset_data_available_arg(listener.get(), &ClientChannel::OnReplyData, this, true);
  // The id is the reader's GUID, known only once it exists. Until filter_* are set the filter
  // accepts nothing (no reply is keyed {0,0}), and no reply to us can exist before our first
  // request anyway.
  reply_reader_ = Entity(dds_create_reader(subscriber_.get(), reply_topic_.get(), ReplyReaderQos().get(), listener.get()),
                         "dds_create_reader(reply)");
  id_ = EntityGuid(reply_reader_.get());
  filter_lo_.store(id_.lo, std::memory_order_relaxed);
  filter_hi_.store(id_.hi, std::memory_order_release);
}

ClientChannel::~ClientChannel() {
  reply_reader_.reset();
  request_writer_.reset();
}

bool ClientChannel::Filter(const void* sample, void* arg) {
  const auto* self = static_cast<const ClientChannel*>(arg);
  const auto* reply = static_cast<const framegraph_wire_Reply*>(sample);
  return reply->client_hi == self->filter_hi_.load(std::memory_order_acquire) &&
         reply->client_lo == self->filter_lo_.load(std::memory_order_relaxed);
}

void ClientChannel::OnReplyData(dds_entity_t reader, void* arg) {
  auto* self = static_cast<ClientChannel*>(arg);
  try {
    TakeEach<framegraph_wire_Reply>(reader, [self](const framegraph_wire_Reply& reply) {
      if (reply.client_hi != self->id_.hi || reply.client_lo != self->id_.lo) {
        self->foreign_.fetch_add(1, std::memory_order_relaxed);
        return;
      }
      self->replies_.fetch_add(1, std::memory_order_relaxed);
      try {
        self->on_reply_(reply);
      } catch (const std::exception& e) {
        Logger()->error("reply handler failed: {}", e.what());
      }
    });
  } catch (...) {
    Logger()->error("reply listener: unexpected exception");
  }
}

bool ClientChannel::Connected() const {
  dds_publication_matched_status_t pub{};
  if (dds_get_publication_matched_status(request_writer_.get(), &pub) < 0) return false;
  return pub.current_count > 0;
}

bool ClientChannel::WaitConnected(std::chrono::nanoseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!Connected()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  return true;
}

bool ClientChannel::TrySend(const framegraph_wire_Request& request) {
  const dds_return_t rc = dds_write(request_writer_.get(), &request);
  if (rc == DDS_RETCODE_TIMEOUT) return false;
  CheckDds(rc, "dds_write(request)");
  return true;
}

}  // namespace framegraph::transport
