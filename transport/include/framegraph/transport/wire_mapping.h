#pragma once

// The one place that maps between the DDS wire structs (idl/framegraph.idl, idl/ros2_tf.idl) and
// core types. Requests get their meaning only from core::Execute; this file just carries them.
//
// Wire → C++ functions copy (they own their result). C++ → wire builders *borrow*: the wire
// struct points into the C++ objects' strings, so those must outlive the dds_write.

#include <cstdint>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "framegraph.h"
#include "ros2_tf.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/core/time.h"
#include "framegraph/transport/domain.h"

namespace framegraph::transport {

// ---- time ----
/// {sec, nanosec} with nanosec in [0, 1e9) (ROS 2 rule: −1.7 s is {−2, 3e8}).
core::TimePoint FromWire(const framegraph_wire_TimeValue& t);
framegraph_wire_TimeValue ToWire(core::TimePoint t);
core::TimePoint FromRos(const builtin_interfaces_msg_dds__Time_& t);
builtin_interfaces_msg_dds__Time_ ToRos(core::TimePoint t);

// ---- ingest ----
/// One framegraph/tf(_static) transform as a core set request (raw quaternion; Execute validates).
core::SetRequest FromWire(const framegraph_wire_StampedTransform& t, bool is_static, std::string_view authority);
/// One ROS 2 TransformStamped: header.frame_id is the parent, child_frame_id the child.
core::SetRequest FromRos(const geometry_msgs_msg_dds__TransformStamped_& t, bool is_static,
                         std::string_view authority);

// ---- ops ----
enum class OpKind : std::uint32_t {
  kSet = 1,
  kLookup = 2,
  kCanTransform = 3,
  kTransformPoint = 4,
  kTransformPose = 5,
  kFrames = 6,
  kConvert = 7,
  kWaitForTransform = 8,
  kGraph = 9,
  kCreateStream = 10,
  kDeleteStream = 11,
  kStats = 12,
  kPing = 13,
};

/// Waits until the lookup (target, source, time) is possible, up to `timeout`; replies as lookup.
struct WaitOp {
  core::TransformQuery query;  // no time travel
  core::Duration timeout{};
};
struct GraphOp {};
/// Publishes X_target_source on framegraph/pose under `name`, at rate_hz (> 0) or on change (0).
struct CreateStreamOp {
  std::string name;
  std::string target;
  std::string source;
  double rate_hz = 0;
};
struct DeleteStreamOp {
  std::string name;
};
struct StatsOp {};
struct PingOp {};

/// Everything a request can hold: a core request (meaning given by core::Execute) or one of the
/// service's own ops.
using ServiceOp = std::variant<core::Request, WaitOp, GraphOp, CreateStreamOp, DeleteStreamOp, StatsOp, PingOp>;
/// Service-only ops are not allowed in a batch of more than one op.
bool IsBatchable(const ServiceOp& op);

/// Unknown kinds and malformed values are kInvalidArgument naming them.
core::Result<ServiceOp> FromWire(const framegraph_wire_Op& op);

// ---- results ----
/// The server's 1 Hz statistics (framegraph/stats and the stats op).
struct StatsSnapshot {
  std::string server_id;
  core::TimePoint stamp{};
  std::uint64_t frames = 0;
  std::uint64_t transforms_total = 0;
  double transforms_per_s = 0;
  std::uint64_t requests_total = 0;
  double requests_per_s = 0;
  double reply_latency_p50_us = 0;
  double reply_latency_p99_us = 0;
  std::uint64_t errors = 0;
  std::uint64_t dropped_samples = 0;
  std::uint64_t pose_streams = 0;
  std::uint64_t pose_failures = 0;
  std::uint64_t parked_requests = 0;
};

/// Which op a result answers (OpResult.kind on the wire).
enum class ResultKind : std::uint32_t {
  kCore = 0,  ///< a core::Request: `reply` holds its answer
  kWait = 7,  ///< `reply` holds a LookupReply or an Error
  kGraph = 8,
  kStream = 9,
  kStats = 10,
  kPong = 11,
};

/// One op's outcome. For kCore and kWait, `reply` is the answer (or its Error); for the other
/// kinds `reply` is SetReply on success or the Error.
/// The wire result's payload shape (the ResultBody union's discriminator).
enum class ResultShape : std::uint32_t {
  kError = 0,
  kDone = 1,  ///< no payload: set, stream created/deleted, pong
  kLookup = 2,
  kCanTransform = 3,
  kPoint = 4,
  kPose = 5,
  kFrames = 6,
  kConvert = 7,
  kGraph = 8,
  kStats = 9,
};

struct ServiceResult {
  ResultKind kind = ResultKind::kCore;
  core::Reply reply;
  std::string text;     ///< kGraph: Graphviz
  StatsSnapshot stats;  ///< kStats
};

ServiceResult FromWire(const framegraph_wire_OpResult& result);
StatsSnapshot FromWire(const framegraph_wire_Stats& stats);

/// core::ErrorCode + 1 on the wire (0 = none).
std::uint32_t ToWire(core::ErrorCode code);

// ---- builders (borrowing) ----
/// A wire Request pointing into `ops`. Keep `ops` alive and unchanged while it is used.
class WireRequest {
 public:
  WireRequest(const Guid128& client, std::uint64_t seq, std::span<const ServiceOp> ops);
  WireRequest(const WireRequest&) = delete;
  WireRequest& operator=(const WireRequest&) = delete;
  const framegraph_wire_Request& get() const { return request_; }

 private:
  std::vector<framegraph_wire_Op> ops_;
  std::vector<framegraph_wire_TimeTravelArgs> time_travel_;  // the ops' optional time travel
  framegraph_wire_Request request_{};
};

/// A wire Reply pointing into `results`. Keep `results` alive and unchanged while it is used.
class WireReply {
 public:
  WireReply(const Guid128& client, std::uint64_t seq, std::span<const ServiceResult> results);
  WireReply(const WireReply&) = delete;
  WireReply& operator=(const WireReply&) = delete;
  const framegraph_wire_Reply& get() const { return reply_; }

 private:
  std::vector<framegraph_wire_OpResult> results_;
  std::vector<framegraph_wire_ErrorInfo> reasons_;  // can_transform's optional reason
  std::vector<std::vector<framegraph_wire_FrameEntry>> frames_;
  framegraph_wire_Reply reply_{};
};

/// Fills a wire Stats pointing into `stats`.
framegraph_wire_Stats ToWire(const StatsSnapshot& stats);

/// A wire TransformBatch pointing into `transforms` (parents/children borrowed).
class WireTransformBatch {
 public:
  WireTransformBatch(std::string_view authority, std::span<const core::SetRequest> transforms);
  WireTransformBatch(const WireTransformBatch&) = delete;
  WireTransformBatch& operator=(const WireTransformBatch&) = delete;
  const framegraph_wire_TransformBatch& get() const { return batch_; }

 private:
  std::string authority_;
  std::vector<framegraph_wire_StampedTransform> items_;
  framegraph_wire_TransformBatch batch_{};
};

/// A ROS 2 TFMessage pointing into `transforms`.
class RosTfMessage {
 public:
  explicit RosTfMessage(std::span<const core::SetRequest> transforms);
  RosTfMessage(const RosTfMessage&) = delete;
  RosTfMessage& operator=(const RosTfMessage&) = delete;
  const tf2_msgs_msg_dds__TFMessage_& get() const { return message_; }

 private:
  std::vector<geometry_msgs_msg_dds__TransformStamped_> items_;
  tf2_msgs_msg_dds__TFMessage_ message_{};
};

}  // namespace framegraph::transport
