#include "framegraph/client/pose_subscription.h"

#include <atomic>

#include "client_access.h"
#include "guarded.h"
#include "framegraph.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::client {

// Its own topic entity, because Cyclone's filter is per topic entity and must be set before the
// reader exists; the reader is deleted first (it waits for a running callback).
class PoseSubscription::Impl {
 public:
  Impl(dds_entity_t participant, std::string name, std::function<void(const PoseUpdate&)> callback)
      : name_(std::move(name)), callback_(std::move(callback)) {
    topic_ = transport::CreateTopic(participant, &framegraph_wire_PoseSample_desc, transport::kPoseTopic);
    dds_topic_filter filter{};
    filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
    filter.f.sample_arg = &Impl::Filter;
    filter.arg = this;
    transport::CheckDds(dds_set_topic_filter_extended(topic_.get(), &filter), "dds_set_topic_filter_extended");
    transport::Listener listener(this);
    dds_lset_data_available_arg(listener.get(), &Impl::OnData, this, true);
    reader_ = transport::Entity(
        dds_create_reader(participant, topic_.get(), transport::PoseReaderQos().get(), listener.get()),
        "dds_create_reader(pose)");
  }
  ~Impl() {
    reader_.reset();
    topic_.reset();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static bool Filter(const void* sample, void* arg) {
    const auto* self = static_cast<const Impl*>(arg);
    return self->name_ == transport::StreamNameOf(*static_cast<const framegraph_wire_PoseSample*>(sample));
  }
  static void OnData(dds_entity_t reader, void* arg) {
    auto* self = static_cast<Impl*>(arg);
    internal::Guarded("pose callback failed", [&] {
      transport::TakeEach<framegraph_wire_PoseSample, 8>(reader, [self](const framegraph_wire_PoseSample& s) {
        const PoseUpdate update = transport::FromWire(s);
        // A replica taking the stream over (OWNERSHIP EXCLUSIVE) may send a sample the previous
        // one already sent, or its TRANSIENT_LOCAL history may be older: seq is the same number
        // from every replica, so anything not newer than what was delivered is dropped. Cyclone
        // runs one listener call at a time per reader: last_seq_ needs no lock.
        if (self->has_last_ && update.seq <= self->last_seq_) {
          self->dropped_.fetch_add(1, std::memory_order_relaxed);
          return;
        }
        self->has_last_ = true;
        self->last_seq_ = update.seq;
        self->received_.fetch_add(1, std::memory_order_relaxed);
        self->callback_(update);
      });
    });
  }

  std::string name_;
  std::function<void(const PoseUpdate&)> callback_;
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> dropped_{0};
  bool has_last_ = false;  // the listener's only
  std::uint64_t last_seq_ = 0;
  transport::Entity topic_;
  transport::Entity reader_;
};

PoseSubscription::PoseSubscription(Client& client, std::string name, std::function<void(const PoseUpdate&)> callback)
    : impl_(std::make_unique<Impl>(internal::ClientAccess::Participant(client), std::move(name), std::move(callback))) {}
PoseSubscription::~PoseSubscription() = default;

std::uint64_t PoseSubscription::received() const { return impl_->received(); }
std::uint64_t PoseSubscription::dropped() const { return impl_->dropped(); }

}  // namespace framegraph::client
