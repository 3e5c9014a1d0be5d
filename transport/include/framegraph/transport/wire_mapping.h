#pragma once

// The one place where the DDS wire structs (idl/framegraph.idl, idl/ros2_tf.idl) meet core types:
// ops, results, stats, pose samples and transform batches. Nothing else in framegraph reads or
// fills a framegraph_wire_* or ROS 2 struct field by field. Requests get their meaning only from
// the server's dispatcher; this file just carries them.
//
// Wire → C++ functions copy (they own their result). C++ → wire builders *borrow*: the wire struct
// points into the C++ objects' strings, so those must outlive the dds_write.
//
// What the wire cannot carry (a stamp beyond int32 seconds, a string holding a NUL byte, a timeout
// beyond uint32 milliseconds) is refused by CheckWireLimits before anything is built, with
// kInvalidArgument naming the field; builders assume it passed, and never wrap or cut a value.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "framegraph.h"
#include "ros2_tf.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/core/service.h"
#include "framegraph/core/time.h"
#include "framegraph/transport/domain.h"

namespace framegraph::transport {

// ---- time ----
/// {sec, nanosec} with nanosec in [0, 1e9) (ROS 2 rule: −1.7 s is {−2, 3e8}).
core::TimePoint FromWire(const framegraph_wire_TimeValue& t);
/// Precondition: FitsWire(t).
framegraph_wire_TimeValue ToWire(core::TimePoint t);
core::TimePoint FromRos(const builtin_interfaces_msg_dds__Time_& t);
builtin_interfaces_msg_dds__Time_ ToRos(core::TimePoint t);
/// Whether `t` has an int32 seconds field: [−2^31, 2^31) s.
bool FitsWire(core::TimePoint t);

// ---- ingest (framegraph/tf, framegraph/tf_static, rt/tf, rt/tf_static) ----
/// One framegraph/tf(_static) transform as a core set request (raw quaternion; Execute validates).
core::SetRequest FromWire(const framegraph_wire_StampedTransform& t, bool is_static, std::string_view authority);
/// One ROS 2 TransformStamped: header.frame_id is the parent, child_frame_id the child.
core::SetRequest FromRos(const geometry_msgs_msg_dds__TransformStamped_& t, bool is_static,
                         std::string_view authority);
/// The batch's authority (free text; "" when absent).
std::string_view AuthorityOf(const framegraph_wire_TransformBatch& batch);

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

// ---- ops ----
/// The Op union's discriminator. Kept apart from ServiceOp's variant index on purpose: the wire
/// numbers are a contract (idl/framegraph.idl), the variant order is not; wire_mapping.cc ties the
/// two with static_asserts and exhaustive visits.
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
  kCompose = 14,
  kInverse = 15,
  kApply = 16,
  kSlerp = 17,
  kAngle = 18,
  kMean = 19,
  kComposePoses = 20,
  kInversePose = 21,
  kInterpolate = 22,
};
OpKind KindOf(const core::ServiceOp& op);

/// kOk, or kInvalidArgument naming the first value of `ops` that the wire cannot carry: a stamp
/// or time outside int32 seconds, a string holding a NUL byte, a wait timeout beyond uint32 ms.
core::Status CheckWireLimits(std::span<const core::ServiceOp> ops);

/// Unknown kinds and malformed values are kInvalidArgument naming them.
core::Result<core::ServiceOp> FromWire(const framegraph_wire_Op& op);

/// Room for the wire elements that a wire struct points at. Its capacity is fixed before the first
/// Add, so an element never moves once placed; up to kInline sit in the object itself. A request's
/// usual single op, or a reply's single result, then costs no allocation: with a std::vector and
/// five std::deque (each of which allocates twice even when empty) a one-lookup WireRequest made
/// 12 malloc/free pairs, ~2,400 of a round trip's instructions (tests/load/perf_notes.md).
template <typename T>
class PinnedBuffer {
 public:
  static constexpr std::size_t kInline = 8;
  PinnedBuffer() = default;
  PinnedBuffer(const PinnedBuffer&) = delete;  // the wire struct points into it: never copied or moved
  PinnedBuffer& operator=(const PinnedBuffer&) = delete;
  /// Room for `capacity` elements in all; once, before the first Add.
  void Reserve(std::size_t capacity) {
    capacity_ = capacity;
    if (capacity > kInline) heap_.reserve(capacity);
  }
  /// A zeroed element at the end. Precondition: fewer than the reserved capacity were added.
  T& Add() {
    T* slot = capacity_ > kInline ? &heap_.emplace_back() : &inline_[size_];
    ++size_;
    *slot = T{};
    return *slot;
  }
  /// Add, for a buffer that is often left empty: the first call reserves `capacity` (so a large
  /// request without such elements reserves nothing).
  T& AddReserving(std::size_t capacity) {
    if (capacity_ == 0) Reserve(capacity);
    return Add();
  }
  std::size_t capacity() const { return capacity_; }
  std::size_t size() const { return size_; }
  T* data() { return capacity_ > kInline ? heap_.data() : inline_.data(); }

 private:
  std::array<T, kInline> inline_;  // left uninitialised: Add zeroes what it hands out
  std::vector<T> heap_;
  std::size_t capacity_ = 0;
  std::size_t size_ = 0;
};

/// A wire Request pointing into `ops`. Keep `ops` alive and unchanged while it is used.
/// Precondition: CheckWireLimits(ops) passed.
class WireRequest {
 public:
  WireRequest(const Guid128& client, std::uint64_t seq, std::span<const core::ServiceOp> ops);
  WireRequest(const WireRequest&) = delete;
  WireRequest& operator=(const WireRequest&) = delete;
  const framegraph_wire_Request& get() const { return request_; }

 private:
  PinnedBuffer<framegraph_wire_Op> ops_;
  PinnedBuffer<framegraph_wire_TimeTravelArgs> time_travel_;  // the ops' optional time travel
  // The algebra's lists, one wire buffer per list. The outer vectors may grow: a moved vector keeps
  // its buffer, so the sequences pointing into the inner ones stay valid.
  std::vector<std::vector<framegraph_wire_RotationRep>> reps_;
  std::vector<std::vector<framegraph_wire_Vec3>> vectors_;
  std::vector<std::vector<double>> numbers_;
  std::vector<std::vector<framegraph_wire_RepPose>> poses_;
  PinnedBuffer<framegraph_wire_MeanWeights> weights_;
  framegraph_wire_Request request_{};
};

// ---- results ----
/// The ResultBody union's discriminator (idl/framegraph.idl).
enum class ResultShape : std::uint32_t {
  kError = 0,
  kSet = 1,
  kLookup = 2,  ///< lookup and wait_for_transform
  kCanTransform = 3,
  kPoint = 4,
  kPose = 5,
  kFrames = 6,
  kConvert = 7,
  kGraph = 8,
  kStats = 9,
  kStream = 10,  ///< stream created or deleted
  kPong = 11,
  kRotations = 12,     ///< slerp
  kVectors = 13,       ///< apply
  kAngle = 14,         ///< angle
  kAlgebraPose = 15,   ///< compose or inverse of poses
  kAlgebraPoses = 16,  ///< interpolate
};
ResultShape ShapeOf(const core::ServiceResult& result);

/// An unknown shape or a malformed value is a kParse Error result.
core::ServiceResult FromWire(const framegraph_wire_ResultBody& body);

/// About how many bytes `result` takes serialized (strings and sequences counted; a few bytes of
/// alignment not). The server refuses a reply that would exceed its limit before building it.
std::size_t WireSize(const core::ServiceResult& result);

/// A wire Reply pointing into `results`. Keep `results` alive and unchanged while it is used.
class WireReply {
 public:
  WireReply(const Guid128& client, std::uint64_t seq, std::span<const core::ServiceResult> results);
  WireReply(const WireReply&) = delete;
  WireReply& operator=(const WireReply&) = delete;
  const framegraph_wire_Reply& get() const { return reply_; }

 private:
  PinnedBuffer<framegraph_wire_ResultBody> results_;
  PinnedBuffer<framegraph_wire_ErrorInfo> reasons_;  // can_transform's optional reason
  // One wire buffer per list; as in WireRequest, the outer vectors may grow.
  std::vector<std::vector<framegraph_wire_FrameEntry>> frames_;
  std::vector<std::vector<framegraph_wire_ConvertResult>> rotations_;  // slerp
  std::vector<std::vector<framegraph_wire_Vec3>> vectors_;             // apply
  std::vector<std::vector<framegraph_wire_PoseRepResult>> poses_;      // interpolate
  framegraph_wire_Reply reply_{};
};

/// core::ErrorCode + 1 on the wire (0 = none).
std::uint32_t ToWire(core::ErrorCode code);

// ---- stats (framegraph/stats and the stats op) ----
core::StatsSnapshot FromWire(const framegraph_wire_Stats& stats);
/// Borrows `stats.server_id`.
framegraph_wire_Stats ToWire(const core::StatsSnapshot& stats);

// ---- pose streams (framegraph/pose) ----
core::PoseStreamSample FromWire(const framegraph_wire_PoseSample& sample);
/// Borrows the sample's strings.
framegraph_wire_PoseSample ToWire(const core::PoseStreamSample& sample);
/// The key-only sample of stream `name` (for dds_unregister_instance); borrows `name`.
framegraph_wire_PoseSample PoseStreamKey(const std::string& name);
/// The stream name of a wire pose sample ("" when absent), for reader-side filters.
std::string_view StreamNameOf(const framegraph_wire_PoseSample& sample);

}  // namespace framegraph::transport
