#include "framegraph/client/broadcaster.h"

#include <map>
#include <mutex>
#include <stdexcept>

#include "client_access.h"
#include "framegraph.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::client {
namespace {

/// Throws std::invalid_argument naming the first value of `transforms` the wire cannot carry:
/// a stamp outside int32 seconds would wrap and a NUL would cut a name, silently, on the topic.
void CheckFitsWire(const std::vector<core::SetRequest>& transforms, std::string_view authority) {
  std::vector<core::ServiceOp> ops;
  ops.reserve(transforms.size());
  for (const core::SetRequest& t : transforms) {
    core::SetRequest s = t;
    s.authority = authority;
    ops.emplace_back(core::Request(std::move(s)));
  }
  if (core::Status s = transport::CheckWireLimits(ops); !s) throw std::invalid_argument(s.error().message);
}

/// A writer of TransformBatch samples on `topic_name` with `qos`.
class BatchWriter {
 public:
  BatchWriter(dds_entity_t participant, const char* topic_name, const transport::Qos& qos, std::string authority)
      : authority_(std::move(authority)) {
    topic_ = transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, topic_name);
    writer_ = transport::Entity(dds_create_writer(participant, topic_.get(), qos.get(), nullptr),
                                std::string("dds_create_writer(") + topic_name + ")");
  }
  void Write(const std::vector<core::SetRequest>& transforms) const {
    CheckFitsWire(transforms, authority_);
    const transport::WireTransformBatch wire(authority_, transforms);
    transport::CheckDds(dds_write(writer_.get(), &wire.get()), "dds_write(transforms)");
  }
  bool Matched() const {
    dds_publication_matched_status_t st{};
    if (dds_get_publication_matched_status(writer_.get(), &st) < 0) return false;
    return st.current_count > 0;
  }

 private:
  std::string authority_;
  transport::Entity topic_;
  transport::Entity writer_;
};

}  // namespace

core::SetRequest MakeSet(const std::string& parent, const std::string& child, core::TimePoint stamp,
                         const core::RigidTransform& X_PC, bool is_static) {
  core::SetRequest s;
  s.parent = parent;
  s.child = child;
  s.stamp = stamp;
  s.is_static = is_static;
  s.p_PoCo_P = X_PC.translation();
  const Eigen::Quaterniond& q = X_PC.rotation().quaternion();
  s.q_PC = {q.w(), q.x(), q.y(), q.z()};
  return s;
}

// ---- Broadcaster -----------------------------------------------------------------------------
class Broadcaster::Impl {
 public:
  Impl(dds_entity_t participant, std::string authority, const BroadcasterQos& qos)
      : writer(participant, transport::kTfTopic, WriterQos(qos), std::move(authority)) {}
  BatchWriter writer;

 private:
  // The framegraph/tf writer QoS with the caller's history and blocking time.
  static transport::Qos WriterQos(const BroadcasterQos& qos) {
    if (qos.history_depth < 0) throw std::invalid_argument("BroadcasterQos: negative history_depth");
    if (qos.max_blocking.count() < 0) throw std::invalid_argument("BroadcasterQos: negative max_blocking");
    transport::Qos q = transport::TfWriterQos();
    q.Reliable(DDS_MSECS(qos.max_blocking.count()));
    if (qos.history_depth > 0) {
      q.KeepLast(qos.history_depth);
    } else {
      q.KeepAll();
    }
    return q;
  }
};

Broadcaster::Broadcaster(Client& client, std::string authority, BroadcasterQos qos)
    : impl_(std::make_unique<Impl>(internal::ClientAccess::Participant(client), std::move(authority), qos)) {}
Broadcaster::~Broadcaster() = default;

void Broadcaster::SendTransforms(const std::vector<core::SetRequest>& transforms) { impl_->writer.Write(transforms); }

void Broadcaster::SendTransform(const std::string& parent, const std::string& child, core::TimePoint stamp,
                                const core::RigidTransform& X_PC) {
  SendTransforms({MakeSet(parent, child, stamp, X_PC, false)});
}

bool Broadcaster::Matched() const { return impl_->writer.Matched(); }

// ---- StaticBroadcaster -----------------------------------------------------------------------
class StaticBroadcaster::Impl {
 public:
  Impl(dds_entity_t participant, std::string authority)
      : writer(participant, transport::kTfStaticTopic, transport::TfStaticWriterQos(), std::move(authority)) {}
  std::mutex mutex;  // by_child, and the order of writes
  std::map<std::string, core::SetRequest> by_child;
  BatchWriter writer;
};

StaticBroadcaster::StaticBroadcaster(Client& client, std::string authority)
    : impl_(std::make_unique<Impl>(internal::ClientAccess::Participant(client), std::move(authority))) {}
StaticBroadcaster::~StaticBroadcaster() = default;

void StaticBroadcaster::SendTransforms(const std::vector<core::SetRequest>& transforms) {
  std::lock_guard lock(impl_->mutex);
  std::map<std::string, core::SetRequest> next = impl_->by_child;
  for (const auto& t : transforms) {
    core::SetRequest s = t;
    s.is_static = true;
    next[s.child] = std::move(s);
  }
  std::vector<core::SetRequest> all;
  all.reserve(next.size());
  for (const auto& [child, s] : next) all.push_back(s);
  impl_->writer.Write(all);  // throws before anything is kept
  impl_->by_child = std::move(next);
}

void StaticBroadcaster::SendTransform(const std::string& parent, const std::string& child,
                                      const core::RigidTransform& X_PC) {
  SendTransforms({MakeSet(parent, child, core::kTimeZero, X_PC, true)});
}

}  // namespace framegraph::client
