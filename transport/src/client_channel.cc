#include "framegraph/transport/client_channel.h"

#include <thread>

#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"

namespace framegraph::transport {

ClientChannel::ClientChannel(dds_entity_t participant, ReplyHandler on_reply, MatchedHandler on_matched)
    : on_reply_(std::move(on_reply)), on_matched_(std::move(on_matched)) {
  request_topic_ = CreateTopic(participant, &framegraph_wire_Request_desc, kRequestTopic);
  // A topic entity of our own for the reply reader: Cyclone's filter is per topic entity and
  // must be set before the reader exists.
  reply_topic_ = CreateTopic(participant, &framegraph_wire_Reply_desc, kReplyTopic);
  dds_topic_filter filter{};
  filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
  filter.f.sample_arg = &ClientChannel::Filter;
  filter.arg = this;
  CheckDds(dds_set_topic_filter_extended(reply_topic_.get(), &filter), "dds_set_topic_filter_extended");

  Listener writer_listener(this);
  if (on_matched_) dds_lset_publication_matched_arg(writer_listener.get(), &ClientChannel::OnRequestMatched, this, true);
  request_writer_ = Entity(dds_create_writer(participant, request_topic_.get(), RequestWriterQos().get(),
                                             on_matched_ ? writer_listener.get() : nullptr),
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

void ClientChannel::OnRequestMatched(dds_entity_t /*writer*/, dds_publication_matched_status_t /*status*/,
                                     void* arg) {
  auto* self = static_cast<ClientChannel*>(arg);
  try {
    self->on_matched_();
  } catch (const std::exception& e) {
    Logger()->error("request-matched handler failed: {}", e.what());
  } catch (...) {
    Logger()->error("request-matched handler: unexpected exception");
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
