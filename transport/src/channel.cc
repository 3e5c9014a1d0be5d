#include "framegraph/transport/channel.h"

#include <thread>

#include "framegraph/transport/topics.h"

namespace framegraph::transport {
namespace {
constexpr int kTakeBatch = 16;
}  // namespace

// ---------------------------------------------------------------------------------------------
ServerChannel::ServerChannel(dds_entity_t participant, RequestHandler handler, Dispatch dispatch)
    : handler_(std::move(handler)) {
  request_topic_ = CreateTopic(participant, &framegraph_wire_Request_desc, kRequestTopic);
  reply_topic_ = CreateTopic(participant, &framegraph_wire_Reply_desc, kReplyTopic);

  Listener writer_listener(this);
  dds_lset_publication_matched_arg(writer_listener.get(), &ServerChannel::OnReplyMatched, this, true);
  reply_writer_ = Entity(dds_create_writer(participant, reply_topic_.get(), ReplyWriterQos().get(), writer_listener.get()),
                         "dds_create_writer(reply)");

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
  reply_writer_.reset();
}

void ServerChannel::OnRequestData(dds_entity_t reader, void* arg) {
  static_cast<ServerChannel*>(arg)->TakeAndHandle(reader);
}

void ServerChannel::TakeAndHandle(dds_entity_t reader) {
  ServerChannel* self = this;
  try {
    void* samples[kTakeBatch] = {};
    dds_sample_info_t infos[kTakeBatch];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, kTakeBatch, kTakeBatch);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        try {
          self->handler_(*static_cast<const framegraph_wire_Request*>(samples[i]));
        } catch (const std::exception& e) {
          self->dropped_.fetch_add(1, std::memory_order_relaxed);
          Logger()->error("request handler failed: {}", e.what());
        }
      }
      dds_return_loan(reader, samples, n);
      if (n < kTakeBatch) break;
    }
  } catch (const std::exception& e) {
    Logger()->error("request listener: {}", e.what());
  } catch (...) {
    Logger()->error("request listener: unknown exception");
  }
}

void ServerChannel::OnReplyMatched(dds_entity_t, dds_publication_matched_status_t, void* arg) {
  auto* self = static_cast<ServerChannel*>(arg);
  try {
    self->RefreshMatched();
  } catch (const std::exception& e) {
    Logger()->error("reply matched listener: {}", e.what());
  } catch (...) {
    Logger()->error("reply matched listener: unknown exception");
  }
}

void ServerChannel::RefreshMatched() {
  std::vector<dds_instance_handle_t> handles(64);
  dds_return_t n;
  for (;;) {
    n = dds_get_matched_subscriptions(reply_writer_.get(), handles.data(), handles.size());
    if (n < 0) return;  // writer being deleted
    if (static_cast<std::size_t>(n) <= handles.size()) break;
    handles.resize(static_cast<std::size_t>(n) * 2);
  }
  std::unordered_set<Guid128, Guid128Hash> now;
  for (dds_return_t i = 0; i < n; ++i) {
    dds_builtintopic_endpoint_t* ep =
        dds_get_matched_subscription_data(reply_writer_.get(), handles[static_cast<std::size_t>(i)]);
    if (ep == nullptr) continue;
    now.insert(ToGuid128(ep->key));
    dds_builtintopic_free_endpoint(ep);
  }
  std::vector<Parked> ready;
  {
    std::lock_guard lock(mutex_);
    for (const Guid128& g : now) {
      auto it = parked_.find(g);
      if (it == parked_.end()) continue;
      for (auto& p : it->second) ready.push_back(std::move(p));
      parked_count_ -= it->second.size();
      parked_.erase(it);
    }
    matched_ = std::move(now);
  }
  for (auto& p : ready) p.send();
}

void ServerChannel::RetryParked() {
  {
    std::lock_guard lock(mutex_);
    if (parked_count_ == 0) return;
  }
  RefreshMatched();
}

bool ServerChannel::Write(const framegraph_wire_Reply& reply) {
  const dds_return_t rc = dds_write(reply_writer_.get(), &reply);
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
  Listener listener(this);
  dds_lset_data_available_arg(listener.get(), &ClientChannel::OnReplyData, this, true);
  // The id is the reader's GUID, known only once it exists. Until filter_* are set the filter
  // accepts nothing (no reply is keyed {0,0}), and no reply to us can exist before our first
  // request anyway.
  reply_reader_ = Entity(dds_create_reader(participant, reply_topic_.get(), ReplyReaderQos().get(), listener.get()),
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
    void* samples[kTakeBatch] = {};
    dds_sample_info_t infos[kTakeBatch];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, kTakeBatch, kTakeBatch);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& reply = *static_cast<const framegraph_wire_Reply*>(samples[i]);
        if (reply.client_hi != self->id_.hi || reply.client_lo != self->id_.lo) {
          self->foreign_.fetch_add(1, std::memory_order_relaxed);
          continue;
        }
        self->replies_.fetch_add(1, std::memory_order_relaxed);
        try {
          self->on_reply_(reply);
        } catch (const std::exception& e) {
          Logger()->error("reply handler failed: {}", e.what());
        }
      }
      dds_return_loan(reader, samples, n);
      if (n < kTakeBatch) break;
    }
  } catch (...) {
    Logger()->error("reply listener: unexpected exception");
  }
}

bool ClientChannel::Connected() const {
  dds_publication_matched_status_t pub{};
  dds_subscription_matched_status_t sub{};
  if (dds_get_publication_matched_status(request_writer_.get(), &pub) < 0) return false;
  if (dds_get_subscription_matched_status(reply_reader_.get(), &sub) < 0) return false;
  return pub.current_count > 0 && sub.current_count > 0;
}

bool ClientChannel::WaitConnected(std::chrono::nanoseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!Connected()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  return true;
}

void ClientChannel::Send(const framegraph_wire_Request& request) {
  CheckDds(dds_write(request_writer_.get(), &request), "dds_write(request)");
}

}  // namespace framegraph::transport
