#include "framegraph/client/transform_subscription.h"

#include <atomic>

#include "client_access.h"
#include "guarded.h"
#include "framegraph.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::client {

class TransformSubscription::Impl {
 public:
  Impl(dds_entity_t participant, Callback callback) : callback_(std::move(callback)) {
    tf_topic_ = transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfTopic);
    static_topic_ =
        transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfStaticTopic);
    // One listener argument per topic: the callback must know which one a sample came from, and
    // the wire sample does not say.
    transport::Listener tf_listener(&dynamic_);
    dds_lset_data_available_arg(tf_listener.get(), &Impl::OnData, &dynamic_, true);
    transport::Listener static_listener(&static_);
    dds_lset_data_available_arg(static_listener.get(), &Impl::OnData, &static_, true);
    tf_reader_ = transport::Entity(
        dds_create_reader(participant, tf_topic_.get(), transport::TfReaderQos().get(), tf_listener.get()),
        "dds_create_reader(framegraph/tf)");
    static_reader_ = transport::Entity(dds_create_reader(participant, static_topic_.get(),
                                                         transport::TfStaticReaderQos().get(), static_listener.get()),
                                       "dds_create_reader(framegraph/tf_static)");
  }
  ~Impl() {
    // Readers first: deleting one waits for its running callback.
    tf_reader_.reset();
    static_reader_.reset();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }

 private:
  struct Source {
    Impl* self;
    bool is_static;
  };

  static void OnData(dds_entity_t reader, void* arg) {
    const auto* source = static_cast<const Source*>(arg);
    Impl* self = source->self;
    internal::Guarded("transform subscription callback failed", [&] {
      std::vector<core::SetRequest> transforms;
      transport::TakeEach<framegraph_wire_TransformBatch, 16>(reader, [&](const framegraph_wire_TransformBatch& batch) {
        const std::string_view authority = transport::AuthorityOf(batch);
        transforms.clear();
        transforms.reserve(batch.transforms._length);
        for (std::uint32_t i = 0; i < batch.transforms._length; ++i) {
          transforms.push_back(transport::FromWire(batch.transforms._buffer[i], source->is_static, authority));
        }
        self->received_.fetch_add(1, std::memory_order_relaxed);
        self->callback_(transforms);
      });
    });
  }

  Callback callback_;
  std::atomic<std::uint64_t> received_{0};
  Source dynamic_{this, false};
  Source static_{this, true};
  transport::Entity tf_topic_;
  transport::Entity static_topic_;
  transport::Entity tf_reader_;
  transport::Entity static_reader_;
};

TransformSubscription::TransformSubscription(Client& client, Callback callback)
    : impl_(std::make_unique<Impl>(internal::ClientAccess::Participant(client), std::move(callback))) {}
TransformSubscription::~TransformSubscription() = default;

std::uint64_t TransformSubscription::received() const { return impl_->received(); }

}  // namespace framegraph::client
