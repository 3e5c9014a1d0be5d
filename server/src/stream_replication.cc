#include "framegraph/server/stream_replication.h"

#include <algorithm>

#include "framegraph.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"

namespace framegraph::server {
namespace {

std::int64_t WallClockNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

StreamReplication::StreamReplication(dds_entity_t participant, std::chrono::milliseconds ack_timeout,
                                     std::function<void(Change)> on_change, std::shared_ptr<spdlog::logger> log)
    : ack_timeout_(DDS_MSECS(ack_timeout.count())), on_change_(std::move(on_change)), log_(std::move(log)) {
  topic_ = transport::CreateTopic(participant, &framegraph_wire_PoseStreamDefinition_desc, transport::kPoseStreamsTopic);
  writer_ = transport::Entity(
      dds_create_writer(participant, topic_.get(), transport::PoseStreamsWriterQos().get(), nullptr),
      "dds_create_writer(pose_streams)");
  transport::Listener listener(this);
  dds_lset_data_available_arg(listener.get(), &StreamReplication::OnData, this, true);
  reader_ = transport::Entity(
      dds_create_reader(participant, topic_.get(), transport::PoseStreamsReaderQos().get(), listener.get()),
      "dds_create_reader(pose_streams)");
}

StreamReplication::~StreamReplication() { reader_.reset(); }

void StreamReplication::OnData(dds_entity_t reader, void* arg) {
  auto* self = static_cast<StreamReplication*>(arg);
  try {
    transport::TakeEach<framegraph_wire_PoseStreamDefinition, 8>(
        reader, [self](const framegraph_wire_PoseStreamDefinition& d) {
          Change c;
          c.op.name = d.stream_name != nullptr ? d.stream_name : "";
          c.op.target = d.target != nullptr ? d.target : "";
          c.op.source = d.source != nullptr ? d.source : "";
          c.op.rate_hz = d.rate_hz;
          c.deleted = d.deleted;
          c.version = d.version;
          self->on_change_(std::move(c));
        });
  } catch (const std::exception& e) {
    self->log_->warn("pose stream definitions: {}", e.what());
  } catch (...) {
    self->log_->warn("pose stream definitions: unknown exception");
  }
}

core::Status StreamReplication::WriteLocked(const std::string& name, const Change& change) {
  framegraph_wire_PoseStreamDefinition d{};
  d.stream_name = const_cast<char*>(name.c_str());
  d.target = const_cast<char*>(change.op.target.c_str());
  d.source = const_cast<char*>(change.op.source.c_str());
  d.rate_hz = change.op.rate_hz;
  d.deleted = change.deleted;
  d.version = change.version;
  const dds_return_t rc = dds_write(writer_.get(), &d);
  if (rc < 0) return core::InvalidArgument(core::StrCat("replicating pose stream '", name, "': dds_write failed: ",
                                                        dds_strretcode(rc)));
  return core::Ok{};
}

void StreamReplication::Wait(const std::string& name) {
  const dds_return_t rc = dds_wait_for_acks(writer_.get(), ack_timeout_);
  if (rc == DDS_RETCODE_TIMEOUT) {
    log_->warn("pose stream '{}': not every replica acknowledged its definition within {} ms; acknowledged anyway",
               name, ack_timeout_ / DDS_NSECS_IN_MSEC);
  } else if (rc < 0) {
    log_->warn("pose stream '{}': dds_wait_for_acks: {}", name, dds_strretcode(rc));
  }
}

core::Status StreamReplication::AcceptedCreate(const core::CreateStreamOp& op) {
  {
    std::lock_guard lock(mutex_);
    Change c;
    c.op = op;
    c.version = WallClockNs();
    if (auto it = known_.find(op.name); it != known_.end()) c.version = std::max(c.version, it->second.version + 2);
    known_.insert_or_assign(op.name, c);
    if (core::Status s = WriteLocked(op.name, c); !s) return s;
  }
  Wait(op.name);  // outside the lock: other changes go on meanwhile
  return core::Ok{};
}

core::Status StreamReplication::AcceptedDelete(const std::string& name) {
  {
    std::lock_guard lock(mutex_);
    Change c;
    c.op.name = name;
    c.deleted = true;
    if (auto it = known_.find(name); it != known_.end()) {
      c.op = it->second.op;
      c.version = it->second.version + 1;
    } else {
      c.version = WallClockNs();  // a stream from the config or a snapshot: never published
    }
    known_.insert_or_assign(name, c);
    if (core::Status s = WriteLocked(name, c); !s) return s;
  }
  Wait(name);
  return core::Ok{};
}

bool StreamReplication::Adopt(const Change& change) {
  std::lock_guard lock(mutex_);
  auto it = known_.find(change.op.name);
  if (it != known_.end() && change.version <= it->second.version) return false;  // ours, or older
  known_.insert_or_assign(change.op.name, change);
  if (core::Status s = WriteLocked(change.op.name, change); !s) log_->warn("{}", s.error().message);
  return true;
}

}  // namespace framegraph::server
