#include "framegraph/server/ingest.h"

#include "framegraph.h"
#include "ros2_tf.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::server {

struct Ingest::Reader {
  Ingest* ingest = nullptr;
  bool is_static = false;
  bool ros = false;
  std::string topic_name;
  transport::Entity topic;
  transport::Entity reader;
};

Ingest::Ingest(dds_entity_t participant, core::FrameGraph& graph, Options options, OnChange on_change,
               std::shared_ptr<spdlog::logger> log, OnServiceSet on_service_set)
    : participant_(participant),
      graph_(graph),
      options_(std::move(options)),
      on_change_(std::move(on_change)),
      log_(std::move(log)),
      on_service_set_(std::move(on_service_set)) {
  AddReader(transport::kTfTopic, false, false);
  AddReader(transport::kTfStaticTopic, true, false);
  if (options_.ros2) {
    AddReader(transport::kRosTfTopic, false, true);
    AddReader(transport::kRosTfStaticTopic, true, true);
  }
}

Ingest::~Ingest() {
  // dds_delete waits for a running listener, so none outlives this object.
  readers_.clear();
}

void Ingest::AddReader(const char* topic, bool is_static, bool ros) {
  auto r = std::make_unique<Reader>();
  r->ingest = this;
  r->is_static = is_static;
  r->ros = ros;
  r->topic_name = topic;
  const dds_topic_descriptor_t* desc = ros ? &tf2_msgs_msg_dds__TFMessage__desc : &framegraph_wire_TransformBatch_desc;
  r->topic = transport::CreateTopic(participant_, desc, topic);
  transport::Qos qos = ros ? (is_static ? transport::RosTfStaticReaderQos() : transport::RosTfReaderQos())
                           : (is_static ? transport::TfStaticReaderQos() : transport::TfReaderQos());
  transport::Listener listener(r.get());
  dds_lset_data_available_arg(listener.get(), &Ingest::OnData, r.get(), true);
  r->reader = transport::Entity(dds_create_reader(participant_, r->topic.get(), qos.get(), listener.get()),
                                "dds_create_reader(ingest)");
  readers_.push_back(std::move(r));
}

bool Ingest::Take(const core::SetRequest& set) {
  if (!set.is_static && options_.future_stamp_tolerance > core::Duration::zero()) {
    const auto now = std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
    if (set.stamp > now + options_.future_stamp_tolerance) {
      drops_.future.fetch_add(1, std::memory_order_relaxed);
      log_->debug("dropped transform {} -> {}: stamped {} s, ahead of the clock", set.parent, set.child,
                  core::FormatSeconds(set.stamp));
      return false;
    }
  }
  core::Reply r = core::Execute(graph_, core::Request(set));
  if (const auto* e = std::get_if<core::Error>(&r)) {
    drops_.invalid.fetch_add(1, std::memory_order_relaxed);
    log_->debug("dropped transform {} -> {}: {}", set.parent, set.child, e->message);
    return false;
  }
  transforms_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void Ingest::OnData(dds_entity_t reader, void* arg) {
  auto* r = static_cast<Reader*>(arg);
  Ingest* self = r->ingest;
  try {
    bool changed = false;
    const auto after_batch = [self, &changed] {
      if (changed && self->on_change_) self->on_change_();
      changed = false;
    };
    // Both topic types carry a sequence of transforms; only the element conversion differs.
    const auto take_all = [self, &changed](const auto& transforms, const auto& convert) {
      if (transforms._length > transport::kMaxTransformsPerSample) {
        self->drops_.oversize.fetch_add(transforms._length, std::memory_order_relaxed);
        return;
      }
      for (std::uint32_t k = 0; k < transforms._length; ++k) changed |= self->Take(convert(transforms._buffer[k]));
    };
    if (r->ros) {
      transport::TakeEach<tf2_msgs_msg_dds__TFMessage_>(
          reader,
          [r, &take_all](const tf2_msgs_msg_dds__TFMessage_& m) {
            take_all(m.transforms, [r](const geometry_msgs_msg_dds__TransformStamped_& t) {
              return transport::FromRos(t, r->is_static, r->topic_name);
            });
          },
          after_batch);
      return;
    }
    transport::TakeEach<framegraph_wire_TransformBatch>(
        reader,
        [self, r, &take_all, &changed](const framegraph_wire_TransformBatch& b) {
          const std::string_view authority = transport::AuthorityOf(b);
          if (!self->options_.own_authority.empty() && authority == self->options_.own_authority) return;
          if (self->on_service_set_ && authority.starts_with("framegraph-service:")) {
            // Another replica's accepted sets: taken, then handed on (replication, snapshot).
            if (b.transforms._length > transport::kMaxTransformsPerSample) {
              self->drops_.oversize.fetch_add(b.transforms._length, std::memory_order_relaxed);
              return;
            }
            for (std::uint32_t k = 0; k < b.transforms._length; ++k) {
              const core::SetRequest set = transport::FromWire(b.transforms._buffer[k], r->is_static, authority);
              if (self->Take(set)) {
                changed = true;
                self->on_service_set_(set);
              }
            }
            return;
          }
          take_all(b.transforms, [r, authority](const framegraph_wire_StampedTransform& t) {
            return transport::FromWire(t, r->is_static, authority);
          });
        },
        after_batch);
  } catch (const std::exception& e) {
    self->log_->error("ingest listener on {}: {}", r->topic_name, e.what());
  } catch (...) {
    self->log_->error("ingest listener on {}: unknown exception", r->topic_name);
  }
}

}  // namespace framegraph::server
