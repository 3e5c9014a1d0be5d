#include "framegraph/server/replication.h"

#include <algorithm>
#include <vector>

#include "framegraph.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::server {
namespace {

bool SameTransform(const core::SetRequest& a, const core::SetRequest& b) {
  return a.parent == b.parent && a.child == b.child && a.stamp == b.stamp && a.is_static == b.is_static &&
         a.p_PoCo_P == b.p_PoCo_P && a.q_PC == b.q_PC;
}

}  // namespace

Replication::Replication(dds_entity_t participant, const std::string& server_id, std::chrono::milliseconds ack_timeout,
                         std::shared_ptr<spdlog::logger> log)
    : authority_(std::string(kAuthorityPrefix) + server_id),
      ack_timeout_(DDS_MSECS(ack_timeout.count())),
      log_(std::move(log)) {
  tf_topic_ = transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfTopic);
  tf_static_topic_ = transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfStaticTopic);
  tf_writer_ = transport::Entity(
      dds_create_writer(participant, tf_topic_.get(), transport::TfWriterQos().get(), nullptr), "dds_create_writer(tf)");
  tf_static_writer_ = transport::Entity(
      dds_create_writer(participant, tf_static_topic_.get(), transport::TfStaticWriterQos().get(), nullptr),
      "dds_create_writer(tf_static)");
}

bool Replication::KeepStaticLocked(const core::SetRequest& set, bool local) {
  auto it = statics_.find(set.child);
  if (it != statics_.end() && SameTransform(it->second.set, set)) return false;
  Kept kept{set, local, std::chrono::steady_clock::now()};
  kept.set.authority = authority_;
  statics_.insert_or_assign(set.child, std::move(kept));
  return true;
}

core::Status Replication::WriteStaticsLocked() {
  std::vector<core::SetRequest> all;
  all.reserve(statics_.size());
  for (const auto& [child, kept] : statics_) all.push_back(kept.set);
  transport::WireTransformBatch batch(authority_, all);
  const dds_return_t rc = dds_write(tf_static_writer_.get(), &batch.get());
  if (rc < 0) return core::InvalidArgument(std::string("replicating the set: dds_write failed: ") + dds_strretcode(rc));
  return core::Ok{};
}

core::Status Replication::Publish(const core::SetRequest& set) {
  dds_entity_t writer = 0;
  {
    std::lock_guard lock(mutex_);
    if (set.is_static) {
      if (KeepStaticLocked(set, true)) {
        if (core::Status s = WriteStaticsLocked(); !s) return s;
      }
      writer = tf_static_writer_.get();
    } else {
      transport::WireTransformBatch batch(authority_, std::span<const core::SetRequest>(&set, 1));
      const dds_return_t rc = dds_write(tf_writer_.get(), &batch.get());
      if (rc < 0) return core::InvalidArgument(std::string("replicating the set: dds_write failed: ") + dds_strretcode(rc));
      writer = tf_writer_.get();
    }
  }
  // Outside the lock: other sets go on meanwhile. Every matched reader (the other replicas, and
  // any subscriber) must have the sample before the client hears "ok".
  const dds_return_t rc = dds_wait_for_acks(writer, ack_timeout_);
  if (rc == DDS_RETCODE_TIMEOUT) {
    std::lock_guard lock(mutex_);
    if (ack_timeouts_++ % 100 == 0) {
      log_->warn("set {} -> {}: not every reader acknowledged within {} ms (a replica or subscriber may be gone); "
                 "acknowledged anyway ({} such sets so far)",
                 set.parent, set.child, ack_timeout_ / DDS_NSECS_IN_MSEC, ack_timeouts_);
    }
  } else if (rc < 0) {
    log_->warn("set {} -> {}: dds_wait_for_acks: {}", set.parent, set.child, dds_strretcode(rc));
  }
  return core::Ok{};
}

void Replication::Adopt(const core::SetRequest& set, std::string_view from_authority) {
  if (!set.is_static) return;
  std::lock_guard lock(mutex_);
  auto it = statics_.find(set.child);
  if (it != statics_.end() && !SameTransform(it->second.set, set) && it->second.local &&
      std::chrono::steady_clock::now() - it->second.changed < kConflictWindow && from_authority < authority_) {
    // A conflict we win (class comment): ours stays, and goes out again for the loser to adopt.
    if (core::Status s = WriteStaticsLocked(); !s) log_->warn("republishing service statics: {}", s.error().message);
    return;
  }
  if (!KeepStaticLocked(set, false)) return;
  if (core::Status s = WriteStaticsLocked(); !s) log_->warn("republishing service statics: {}", s.error().message);
}

std::vector<std::string> Replication::ReachedParticipants() const {
  const std::vector<transport::Guid128> dynamic = transport::MatchedParticipants(tf_writer_.get(), /*is_writer=*/true);
  std::vector<std::string> out;
  for (const transport::Guid128& g : transport::MatchedParticipants(tf_static_writer_.get(), /*is_writer=*/true)) {
    if (std::find(dynamic.begin(), dynamic.end(), g) != dynamic.end()) {
      out.push_back(transport::ToString(transport::ParticipantOf(g)));
    }
  }
  return out;
}

std::uint64_t Replication::ack_timeouts() const {
  std::lock_guard lock(mutex_);
  return ack_timeouts_;
}

}  // namespace framegraph::server
