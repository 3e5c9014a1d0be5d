#include "framegraph/transport/wire_mapping.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <variant>

namespace framegraph::transport {
namespace {

// ---------------------------------------------------------------------------------------------
// The contract's numbers, tied to the C++ types they stand for. A new alternative in any of these
// variants (or a new enumerator) stops the build here until the wire has a number for it.

/// For the exhaustive if-constexpr chains below: a branch that no type reaches. ([[maybe_unused]]:
/// clang 14 counts a use inside a discarded branch as none, -Wunused-const-variable.)
template <typename>
[[maybe_unused]] inline constexpr bool kAlwaysFalse = false;

static_assert(std::variant_size_v<core::Request> == 15, "core::Request changed: map it to OpKind below");
static_assert(std::variant_size_v<core::ServiceOp> == 7, "core::ServiceOp changed: map it to OpKind below");
static_assert(std::variant_size_v<core::Reply> == 12, "core::Reply changed: map it to ResultShape below");
static_assert(std::variant_size_v<core::ServiceResult> == 5, "core::ServiceResult changed: map it to ResultShape");
// RotationRep's union discriminator is the variant index and RotationKind's value (the IDL says so).
static_assert(std::variant_size_v<core::RotationRep> == 6, "core::RotationRep changed: extend the RotationRep union");
static_assert(std::is_same_v<std::variant_alternative_t<0, core::RotationRep>, core::QuaternionRep>);
static_assert(std::is_same_v<std::variant_alternative_t<1, core::RotationRep>, core::MatrixRep>);
static_assert(std::is_same_v<std::variant_alternative_t<2, core::RotationRep>, core::EulerRep>);
static_assert(std::is_same_v<std::variant_alternative_t<3, core::RotationRep>, core::RpyRep>);
static_assert(std::is_same_v<std::variant_alternative_t<4, core::RotationRep>, core::AxisAngleRep>);
static_assert(std::is_same_v<std::variant_alternative_t<5, core::RotationRep>, core::RotationVectorRep>);
static_assert(static_cast<std::uint32_t>(core::RotationKind::kQuaternion) == 0);
static_assert(static_cast<std::uint32_t>(core::RotationKind::kRotationVector) == 5);
constexpr std::uint32_t kRotationKinds = 6;
// ErrorInfo.code is ErrorCode + 1 (0 = none); ErrorInfo.extrapolation is ExtrapolationKind.
static_assert(static_cast<std::uint32_t>(core::ErrorCode::kLookup) == 0);
static_assert(static_cast<std::uint32_t>(core::ErrorCode::kParse) == 5, "core::ErrorCode changed: see ErrorInfo");
constexpr std::uint32_t kErrorCodes = 6;
static_assert(static_cast<std::uint32_t>(core::ExtrapolationKind::kNoData) == 3, "see ErrorInfo.extrapolation");
constexpr std::uint32_t kExtrapolationKinds = 4;

constexpr std::int64_t kNsPerSec = 1'000'000'000;

// Borrow a C++ string for a wire char* field (dds_write only reads it).
char* Borrow(const std::string& s) { return const_cast<char*>(s.c_str()); }
std::string Own(const char* s) { return s == nullptr ? std::string() : std::string(s); }

template <typename WireTime>
core::TimePoint TimeFrom(const WireTime& t) {
  return core::FromNanoseconds(static_cast<std::int64_t>(t.sec) * kNsPerSec + static_cast<std::int64_t>(t.nanosec));
}
template <typename WireTime>
WireTime TimeTo(core::TimePoint t) {
  const std::int64_t ns = core::ToNanoseconds(t);
  std::int64_t sec = ns / kNsPerSec;
  std::int64_t rem = ns % kNsPerSec;
  if (rem < 0) {
    rem += kNsPerSec;
    --sec;
  }
  WireTime w{};
  w.sec = static_cast<std::int32_t>(sec);
  w.nanosec = static_cast<std::uint32_t>(rem);
  return w;
}

Eigen::Vector3d Vec(const framegraph_wire_Vec3& v) { return {v.x, v.y, v.z}; }
framegraph_wire_Vec3 Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
core::QuaternionWxyz Quat(const framegraph_wire_Quat& q) { return {q.w, q.x, q.y, q.z}; }
framegraph_wire_Quat Quat(const core::QuaternionWxyz& q) { return {q.w, q.x, q.y, q.z}; }
framegraph_wire_Quat Quat(const core::Rotation& R) {
  const Eigen::Quaterniond& q = R.quaternion();
  return {q.w(), q.x(), q.y(), q.z()};
}
framegraph_wire_Transform3 Xform(const core::RigidTransform& X) {
  return {Vec(X.translation()), Quat(X.rotation())};
}
// Wire results carry canonical unit quaternions produced by the server: no re-validation.
core::RigidTransform TransformFromWire(const framegraph_wire_Transform3& X) {
  const auto& q = X.rotation;
  return core::RigidTransform(core::Rotation::MakeUnchecked(Eigen::Quaterniond(q.w, q.x, q.y, q.z)),
                              Vec(X.translation));
}

core::Result<core::RotationRep> RepFromWire(const framegraph_wire_RotationRep& r, std::string_view field) {
  switch (r._d) {
    case 0:
      return core::RotationRep(core::QuaternionRep{Quat(r._u.quaternion)});
    case 1: {
      const auto& m = r._u.matrix;
      core::MatrixRep rep;
      rep.rows = {{{m.r00, m.r01, m.r02}, {m.r10, m.r11, m.r12}, {m.r20, m.r21, m.r22}}};
      return core::RotationRep(rep);
    }
    case 2: {
      const auto& e = r._u.euler;
      return core::RotationRep(core::EulerRep{Own(e.euler_sequence), {e.a1, e.a2, e.a3}, e.degrees});
    }
    case 3:
      return core::RotationRep(core::RpyRep{r._u.rpy.roll, r._u.rpy.pitch, r._u.rpy.yaw, r._u.rpy.degrees});
    case 4:
      return core::RotationRep(
          core::AxisAngleRep{Vec(r._u.axis_angle.axis), r._u.axis_angle.angle, r._u.axis_angle.degrees});
    case 5:
      return core::RotationRep(core::RotationVectorRep{Vec(r._u.rotation_vector)});
    default:
      static_assert(kRotationKinds == 6);
      return core::InvalidArgument(std::string(field) + ": unknown representation kind " + std::to_string(r._d));
  }
}

framegraph_wire_RotationRep RepToWire(const core::RotationRep& rep) {
  framegraph_wire_RotationRep r{};
  r._d = static_cast<std::uint32_t>(rep.index());
  std::visit(
      [&r](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, core::QuaternionRep>) {
          r._u.quaternion = Quat(v.q);
        } else if constexpr (std::is_same_v<T, core::MatrixRep>) {
          const auto& m = v.rows;
          r._u.matrix = {m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]};
        } else if constexpr (std::is_same_v<T, core::EulerRep>) {
          r._u.euler = {Borrow(v.sequence), v.angles[0], v.angles[1], v.angles[2], v.degrees};
        } else if constexpr (std::is_same_v<T, core::RpyRep>) {
          r._u.rpy = {v.roll, v.pitch, v.yaw, v.degrees};
        } else if constexpr (std::is_same_v<T, core::AxisAngleRep>) {
          r._u.axis_angle = {Vec(v.axis), v.angle, v.degrees};
        } else if constexpr (std::is_same_v<T, core::RotationVectorRep>) {
          r._u.rotation_vector = Vec(v.rotation_vector);
        } else {
          static_assert(kAlwaysFalse<T>, "unmapped rotation representation");
        }
      },
      rep);
  return r;
}

core::TimePoint T(const framegraph_wire_TimeValue& t) { return TimeFrom(t); }
framegraph_wire_TimeValue T(core::TimePoint t) { return TimeTo<framegraph_wire_TimeValue>(t); }

core::TransformQuery QueryFromWire(const framegraph_wire_QueryArgs& args) {
  core::TransformQuery q;
  q.target = Own(args.target);
  q.source = Own(args.source);
  q.time = T(args.time);
  if (args.time_travel._length > 0) {
    const auto& travel = args.time_travel._buffer[0];
    q.time_travel = core::TimeTravel{T(travel.source_time), Own(travel.fixed_frame)};
  }
  return q;
}

// A sequence<T> field pointing at one borrowed element, or empty.
template <typename Sequence, typename Element>
void BorrowOne(Sequence& seq, Element* element) {
  seq._length = seq._maximum = element == nullptr ? 0 : 1;
  seq._buffer = element;
  seq._release = false;
}
template <typename Sequence, typename Elements>
void BorrowAll(Sequence& seq, Elements& elements) {  // a std::vector or a PinnedBuffer
  seq._length = seq._maximum = static_cast<std::uint32_t>(elements.size());
  seq._buffer = elements.data();
  seq._release = false;
}

core::Error ParseError(std::string message) {
  return core::Error{core::ErrorCode::kParse, std::move(message), core::ExtrapolationKind::kNone};
}

core::Error ErrorFromWire(const framegraph_wire_ErrorInfo& e) {
  core::Error error;
  // An unknown code or side from a newer server is kept visible rather than guessed.
  if (e.code >= 1 && e.code <= kErrorCodes) {
    error.code = static_cast<core::ErrorCode>(e.code - 1);
    error.message = Own(e.message);
  } else {
    error.code = core::ErrorCode::kParse;
    error.message = "unknown error code " + std::to_string(e.code) + ": " + Own(e.message);
  }
  error.extrapolation = e.extrapolation < kExtrapolationKinds ? static_cast<core::ExtrapolationKind>(e.extrapolation)
                                                              : core::ExtrapolationKind::kNone;
  return error;
}

framegraph_wire_ErrorInfo ErrorToWire(const core::Error& e) {
  return {ToWire(e.code), Borrow(e.message), static_cast<std::uint32_t>(e.extrapolation)};
}

// ---- CheckWireLimits ----
core::Status CheckString(const std::string& s, std::string_view field) {
  const auto nul = s.find('\0');
  if (nul == std::string::npos) return core::Ok{};
  return core::InvalidArgument(std::string(field) + " holds a NUL byte (at byte " + std::to_string(nul) +
                               "), which the DDS wire cannot carry");
}
core::Status CheckTime(core::TimePoint t, std::string_view field) {
  if (FitsWire(t)) return core::Ok{};
  return core::InvalidArgument(std::string(field) + " " + core::FormatSeconds(t) +
                               " s does not fit the DDS wire's int32 seconds");
}
core::Status CheckQuery(const core::TransformQuery& q) {
  if (core::Status s = CheckString(q.target, "target"); !s) return s;
  if (core::Status s = CheckString(q.source, "source"); !s) return s;
  if (core::Status s = CheckTime(q.time, q.time_travel ? "target_time" : "time"); !s) return s;
  if (q.time_travel) {
    if (core::Status s = CheckTime(q.time_travel->source_time, "source_time"); !s) return s;
    if (core::Status s = CheckString(q.time_travel->fixed, "fixed_frame"); !s) return s;
  }
  return core::Ok{};
}

core::Status CheckRepString(const core::RotationRep& rep, std::string_view field) {
  if (const auto* euler = std::get_if<core::EulerRep>(&rep)) return CheckString(euler->sequence, field);
  return core::Ok{};
}
core::Status CheckRepStrings(const std::vector<core::RotationRep>& reps, std::string_view field) {
  for (const core::RotationRep& r : reps) {
    if (core::Status s = CheckRepString(r, field); !s) return s;
  }
  return core::Ok{};
}
core::Status CheckOutput(const core::RepOutput& output) { return CheckString(output.sequence, "sequence"); }
// A sequence's length is a uint32 on the wire.
core::Status CheckLength(std::size_t n, std::string_view field) {
  if (n <= std::numeric_limits<std::uint32_t>::max()) return core::Ok{};
  return core::InvalidArgument(std::string(field) + " holds " + std::to_string(n) +
                               " items, more than a DDS sequence carries");
}

core::Status CheckLimits(const core::Request& request) {
  struct Check {
    core::Status operator()(const core::SetRequest& r) const {
      if (core::Status s = CheckString(r.parent, "parent"); !s) return s;
      if (core::Status s = CheckString(r.child, "child"); !s) return s;
      if (core::Status s = CheckString(r.authority, "authority"); !s) return s;
      return CheckTime(r.stamp, "stamp");
    }
    core::Status operator()(const core::LookupRequest& r) const { return CheckQuery(r.query); }
    core::Status operator()(const core::CanTransformRequest& r) const { return CheckQuery(r.query); }
    core::Status operator()(const core::TransformPointRequest& r) const { return CheckQuery(r.query); }
    core::Status operator()(const core::FramesRequest&) const { return core::Ok{}; }
    core::Status operator()(const core::ConvertRequest& r) const {
      if (const auto* euler = std::get_if<core::EulerRep>(&r.from)) {
        if (core::Status s = CheckString(euler->sequence, "from.sequence"); !s) return s;
      }
      return CheckString(r.sequence, "sequence");
    }
    core::Status operator()(const core::ComposeRequest& r) const {
      if (core::Status s = CheckLength(r.rotations.size(), "rotations"); !s) return s;
      if (core::Status s = CheckRepStrings(r.rotations, "rotations.euler.sequence"); !s) return s;
      return CheckOutput(r.output);
    }
    core::Status operator()(const core::InverseRequest& r) const {
      if (core::Status s = CheckRepString(r.rotation, "rotation.euler.sequence"); !s) return s;
      return CheckOutput(r.output);
    }
    core::Status operator()(const core::ApplyRequest& r) const {
      if (core::Status s = CheckLength(r.vectors.size(), "vectors"); !s) return s;
      return CheckRepString(r.rotation, "rotation.euler.sequence");
    }
    core::Status operator()(const core::SlerpRequest& r) const {
      if (core::Status s = CheckRepString(r.a, "a.euler.sequence"); !s) return s;
      if (core::Status s = CheckRepString(r.b, "b.euler.sequence"); !s) return s;
      if (core::Status s = CheckLength(r.t.size(), "t"); !s) return s;
      return CheckOutput(r.output);
    }
    core::Status operator()(const core::AngleRequest& r) const {
      if (core::Status s = CheckRepString(r.a, "a.euler.sequence"); !s) return s;
      return CheckRepString(r.b, "b.euler.sequence");
    }
    core::Status operator()(const core::MeanRequest& r) const {
      if (core::Status s = CheckLength(r.rotations.size(), "rotations"); !s) return s;
      if (r.weights) {
        if (core::Status s = CheckLength(r.weights->size(), "weights"); !s) return s;
      }
      if (core::Status s = CheckRepStrings(r.rotations, "rotations.euler.sequence"); !s) return s;
      return CheckOutput(r.output);
    }
    core::Status operator()(const core::ComposePosesRequest& r) const {
      if (core::Status s = CheckLength(r.poses.size(), "poses"); !s) return s;
      for (const core::PoseRep& p : r.poses) {
        if (core::Status s = CheckRepString(p.rotation, "poses.rotation.euler.sequence"); !s) return s;
      }
      return CheckOutput(r.output);
    }
    core::Status operator()(const core::InversePoseRequest& r) const {
      if (core::Status s = CheckRepString(r.pose.rotation, "pose.rotation.euler.sequence"); !s) return s;
      return CheckOutput(r.output);
    }
    core::Status operator()(const core::InterpolateRequest& r) const {
      if (core::Status s = CheckRepString(r.a.rotation, "a.rotation.euler.sequence"); !s) return s;
      if (core::Status s = CheckRepString(r.b.rotation, "b.rotation.euler.sequence"); !s) return s;
      if (core::Status s = CheckLength(r.t.size(), "t"); !s) return s;
      return CheckOutput(r.output);
    }
  };
  return std::visit(Check{}, request);
}

core::Status CheckLimits(const core::ServiceOp& op) {
  struct Check {
    core::Status operator()(const core::Request& r) const { return CheckLimits(r); }
    core::Status operator()(const core::WaitOp& w) const {
      if (core::Status s = CheckQuery(w.query); !s) return s;
      constexpr auto kMaxTimeout = std::chrono::milliseconds(std::numeric_limits<std::uint32_t>::max());
      if (w.timeout > kMaxTimeout || w.timeout < core::Duration::zero()) {
        return core::InvalidArgument("timeout must be in [0, " + std::to_string(kMaxTimeout.count()) + "] ms");
      }
      return core::Ok{};
    }
    core::Status operator()(const core::GraphOp&) const { return core::Ok{}; }
    core::Status operator()(const core::CreateStreamOp& c) const {
      if (core::Status s = CheckString(c.name, "stream_name"); !s) return s;
      if (core::Status s = CheckString(c.target, "target"); !s) return s;
      return CheckString(c.source, "source");
    }
    core::Status operator()(const core::DeleteStreamOp& d) const { return CheckString(d.name, "stream_name"); }
    core::Status operator()(const core::StatsOp&) const { return core::Ok{}; }
    core::Status operator()(const core::PingOp&) const { return core::Ok{}; }
  };
  return std::visit(Check{}, op);
}

// ---- FromWire(ResultBody) helpers ----
core::LookupReply LookupFromWire(const framegraph_wire_LookupResult& l) {
  return core::LookupReply{core::StampedTransform{FromWire(l.stamp), TransformFromWire(l.transform)}};
}

core::FramesReply FramesFromWire(const framegraph_wire_FramesResult& r) {
  core::FramesReply f;
  f.frames.reserve(r.frames._length);
  for (std::uint32_t i = 0; i < r.frames._length; ++i) {
    const auto& e = r.frames._buffer[i];
    core::FrameInfo info;
    info.name = Own(e.name);
    info.parent = Own(e.parent);
    info.is_static = e.is_static;
    info.latest_stamp = FromWire(e.latest_stamp);
    info.oldest_stamp = FromWire(e.oldest_stamp);
    info.sample_count = e.sample_count;
    info.authority = Own(e.authority);
    f.frames.push_back(std::move(info));
  }
  return f;
}

// ---- algebra, wire → core ----
core::Result<core::RepOutput> OutputFromWire(const framegraph_wire_RepOutput& o, std::string_view op) {
  if (o.to_kind >= kRotationKinds) {
    return core::InvalidArgument(std::string(op) + ": unknown 'to' kind " + std::to_string(o.to_kind));
  }
  return core::RepOutput{static_cast<core::RotationKind>(o.to_kind), Own(o.euler_sequence), o.degrees};
}

template <typename Sequence>
core::Result<std::vector<core::RotationRep>> RepsFromWire(const Sequence& seq, std::string_view field) {
  std::vector<core::RotationRep> out;
  out.reserve(seq._length);
  for (std::uint32_t i = 0; i < seq._length; ++i) {
    core::Result<core::RotationRep> r = RepFromWire(seq._buffer[i], field);
    if (!r) return std::move(r).error();
    out.push_back(std::move(*r));
  }
  return out;
}

template <typename Sequence>
std::vector<double> NumbersFromWire(const Sequence& seq) {
  return std::vector<double>(seq._buffer, seq._buffer + seq._length);
}

core::Result<core::PoseRep> PoseFromWire(const framegraph_wire_RepPose& p, std::string_view field) {
  core::Result<core::RotationRep> r = RepFromWire(p.rotation, field);
  if (!r) return std::move(r).error();
  return core::PoseRep{Vec(p.translation), std::move(*r)};
}

core::Result<core::ConvertReply> ConvertFromWire(const framegraph_wire_ConvertResult& c, std::string_view what) {
  core::Result<core::RotationRep> rep = RepFromWire(c.result, what);
  if (!rep) return std::move(rep).error();
  return core::ConvertReply{std::move(*rep), c.gimbal_lock};
}

core::Result<core::PoseResult> PoseResultFromWire(const framegraph_wire_PoseRepResult& p, std::string_view what) {
  core::Result<core::ConvertReply> R = ConvertFromWire(p.rotation, what);
  if (!R) return std::move(R).error();
  return core::PoseResult{Vec(p.translation), std::move(*R)};
}

// The counters have the same names in the wire struct and in StatsSnapshot: one copy both ways.
template <typename From, typename To>
void CopyStatsCounters(const From& from, To& to) {
  to.frames = from.frames;
  to.transforms_total = from.transforms_total;
  to.transforms_per_s = from.transforms_per_s;
  to.requests_total = from.requests_total;
  to.requests_per_s = from.requests_per_s;
  to.reply_latency_p50_us = from.reply_latency_p50_us;
  to.reply_latency_p99_us = from.reply_latency_p99_us;
  to.errors = from.errors;
  to.dropped_samples = from.dropped_samples;
  to.pose_streams = from.pose_streams;
  to.pose_failures = from.pose_failures;
  to.parked_requests = from.parked_requests;
  to.clients = from.clients;
  to.refused_requests = from.refused_requests;
  to.dropped_replies = from.dropped_replies;
  to.pending_waits = from.pending_waits;
  to.reply_writers = from.reply_writers;
}

}  // namespace

// ---- time ------------------------------------------------------------------------------------
core::TimePoint FromWire(const framegraph_wire_TimeValue& t) { return TimeFrom(t); }
framegraph_wire_TimeValue ToWire(core::TimePoint t) { return TimeTo<framegraph_wire_TimeValue>(t); }
core::TimePoint FromRos(const builtin_interfaces_msg_dds__Time_& t) { return TimeFrom(t); }
builtin_interfaces_msg_dds__Time_ ToRos(core::TimePoint t) { return TimeTo<builtin_interfaces_msg_dds__Time_>(t); }

bool FitsWire(core::TimePoint t) {
  // Floor division of nanoseconds into seconds must land in int32.
  const std::int64_t ns = core::ToNanoseconds(t);
  constexpr std::int64_t kMin = static_cast<std::int64_t>(std::numeric_limits<std::int32_t>::min()) * kNsPerSec;
  constexpr std::int64_t kMaxExclusive =
      (static_cast<std::int64_t>(std::numeric_limits<std::int32_t>::max()) + 1) * kNsPerSec;
  return ns >= kMin && ns < kMaxExclusive;
}

std::uint32_t ToWire(core::ErrorCode code) { return static_cast<std::uint32_t>(code) + 1; }

// ---- ingest ----------------------------------------------------------------------------------
core::SetRequest FromWire(const framegraph_wire_StampedTransform& t, bool is_static, std::string_view authority) {
  core::SetRequest s;
  s.parent = Own(t.parent_frame);
  s.child = Own(t.child_frame);
  s.stamp = FromWire(t.stamp);
  s.is_static = is_static;
  s.p_PoCo_P = Vec(t.X_parent_child.translation);
  s.q_PC = Quat(t.X_parent_child.rotation);
  s.authority = std::string(authority);
  return s;
}

core::SetRequest FromRos(const geometry_msgs_msg_dds__TransformStamped_& t, bool is_static,
                         std::string_view authority) {
  core::SetRequest s;
  s.parent = Own(t.header.frame_id);
  s.child = Own(t.child_frame_id);
  s.stamp = FromRos(t.header.stamp);
  s.is_static = is_static;
  const auto& p = t.transform.translation;
  const auto& q = t.transform.rotation;
  s.p_PoCo_P = {p.x, p.y, p.z};
  s.q_PC = {q.w, q.x, q.y, q.z};  // ROS order on the wire is x, y, z, w
  s.authority = std::string(authority);
  return s;
}

std::string_view AuthorityOf(const framegraph_wire_TransformBatch& batch) {
  return batch.authority != nullptr ? std::string_view(batch.authority) : std::string_view();
}

WireTransformBatch::WireTransformBatch(std::string_view authority, std::span<const core::SetRequest> transforms)
    : authority_(authority) {
  items_.reserve(transforms.size());
  for (const core::SetRequest& s : transforms) {
    framegraph_wire_StampedTransform t{};
    t.stamp = ToWire(s.stamp);
    t.parent_frame = Borrow(s.parent);
    t.child_frame = Borrow(s.child);
    t.X_parent_child.translation = Vec(s.p_PoCo_P);
    t.X_parent_child.rotation = Quat(s.q_PC);
    items_.push_back(t);
  }
  batch_.authority = Borrow(authority_);
  BorrowAll(batch_.transforms, items_);
}

RosTfMessage::RosTfMessage(std::span<const core::SetRequest> transforms) {
  items_.reserve(transforms.size());
  for (const core::SetRequest& s : transforms) {
    geometry_msgs_msg_dds__TransformStamped_ t{};
    t.header.stamp = ToRos(s.stamp);
    t.header.frame_id = Borrow(s.parent);
    t.child_frame_id = Borrow(s.child);
    t.transform.translation = {s.p_PoCo_P.x(), s.p_PoCo_P.y(), s.p_PoCo_P.z()};
    t.transform.rotation = {s.q_PC.x, s.q_PC.y, s.q_PC.z, s.q_PC.w};
    items_.push_back(t);
  }
  BorrowAll(message_.transforms, items_);
}

// ---- ops -------------------------------------------------------------------------------------
OpKind KindOf(const core::ServiceOp& op) {
  struct Kind {
    OpKind operator()(const core::Request& r) const {
      struct RequestKind {
        OpKind operator()(const core::SetRequest&) const { return OpKind::kSet; }
        OpKind operator()(const core::LookupRequest&) const { return OpKind::kLookup; }
        OpKind operator()(const core::CanTransformRequest&) const { return OpKind::kCanTransform; }
        OpKind operator()(const core::TransformPointRequest& p) const {
          return std::holds_alternative<core::PoseInput>(p.input) ? OpKind::kTransformPose : OpKind::kTransformPoint;
        }
        OpKind operator()(const core::FramesRequest&) const { return OpKind::kFrames; }
        OpKind operator()(const core::ConvertRequest&) const { return OpKind::kConvert; }
        OpKind operator()(const core::ComposeRequest&) const { return OpKind::kCompose; }
        OpKind operator()(const core::InverseRequest&) const { return OpKind::kInverse; }
        OpKind operator()(const core::ApplyRequest&) const { return OpKind::kApply; }
        OpKind operator()(const core::SlerpRequest&) const { return OpKind::kSlerp; }
        OpKind operator()(const core::AngleRequest&) const { return OpKind::kAngle; }
        OpKind operator()(const core::MeanRequest&) const { return OpKind::kMean; }
        OpKind operator()(const core::ComposePosesRequest&) const { return OpKind::kComposePoses; }
        OpKind operator()(const core::InversePoseRequest&) const { return OpKind::kInversePose; }
        OpKind operator()(const core::InterpolateRequest&) const { return OpKind::kInterpolate; }
      };
      return std::visit(RequestKind{}, r);
    }
    OpKind operator()(const core::WaitOp&) const { return OpKind::kWaitForTransform; }
    OpKind operator()(const core::GraphOp&) const { return OpKind::kGraph; }
    OpKind operator()(const core::CreateStreamOp&) const { return OpKind::kCreateStream; }
    OpKind operator()(const core::DeleteStreamOp&) const { return OpKind::kDeleteStream; }
    OpKind operator()(const core::StatsOp&) const { return OpKind::kStats; }
    OpKind operator()(const core::PingOp&) const { return OpKind::kPing; }
  };
  return std::visit(Kind{}, op);
}

core::Status CheckWireLimits(std::span<const core::ServiceOp> ops) {
  for (const core::ServiceOp& op : ops) {
    if (core::Status s = CheckLimits(op); !s) return s;
  }
  return core::Ok{};
}

core::Result<core::ServiceOp> FromWire(const framegraph_wire_Op& op) {
  const auto& u = op._u;
  // A switch over the contract's numbers: -Wswitch would flag an OpKind left out, and any number
  // that is no OpKind falls through to the error below.
  switch (static_cast<OpKind>(op._d)) {
    case OpKind::kSet: {
      core::SetRequest s;
      s.parent = Own(u.set_transform.parent);
      s.child = Own(u.set_transform.child);
      s.stamp = FromWire(u.set_transform.stamp);
      s.is_static = u.set_transform.is_static;
      s.p_PoCo_P = Vec(u.set_transform.X_parent_child.translation);
      s.q_PC = Quat(u.set_transform.X_parent_child.rotation);
      s.authority = Own(u.set_transform.authority);
      return core::ServiceOp(core::Request(std::move(s)));
    }
    case OpKind::kLookup:
      return core::ServiceOp(core::Request(core::LookupRequest{QueryFromWire(u.lookup)}));
    case OpKind::kCanTransform:
      return core::ServiceOp(core::Request(core::CanTransformRequest{QueryFromWire(u.can_transform)}));
    case OpKind::kTransformPoint:
      return core::ServiceOp(core::Request(
          core::TransformPointRequest{QueryFromWire(u.transform_point.query), Vec(u.transform_point.point)}));
    case OpKind::kTransformPose: {
      const auto& pose = u.transform_pose.pose;
      return core::ServiceOp(core::Request(core::TransformPointRequest{
          QueryFromWire(u.transform_pose.query), core::PoseInput{Vec(pose.translation), Quat(pose.rotation)}}));
    }
    case OpKind::kFrames:
      return core::ServiceOp(core::Request(core::FramesRequest{}));
    case OpKind::kConvert: {
      const auto& args = u.convert;
      core::Result<core::RotationRep> from = RepFromWire(args.from, "convert: 'from'");
      if (!from) return std::move(from).error();
      if (args.to_kind >= kRotationKinds) {
        return core::InvalidArgument("convert: unknown 'to' kind " + std::to_string(args.to_kind));
      }
      core::ConvertRequest c;
      c.from = std::move(*from);
      c.to = static_cast<core::RotationKind>(args.to_kind);
      c.sequence = Own(args.euler_sequence);
      c.degrees = args.degrees;
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kWaitForTransform: {
      core::WaitOp w;
      w.query = QueryFromWire(u.wait_for_transform.query);
      if (w.query.time_travel) return core::InvalidArgument("wait_for_transform: time travel is not supported");
      w.timeout = std::chrono::milliseconds(u.wait_for_transform.timeout_ms);
      return core::ServiceOp(std::move(w));
    }
    case OpKind::kGraph:
      return core::ServiceOp(core::GraphOp{});
    case OpKind::kCreateStream: {
      const auto& args = u.create_stream;
      return core::ServiceOp(
          core::CreateStreamOp{Own(args.stream_name), Own(args.target), Own(args.source), args.rate_hz});
    }
    case OpKind::kDeleteStream:
      return core::ServiceOp(core::DeleteStreamOp{Own(u.delete_stream.stream_name)});
    case OpKind::kStats:
      return core::ServiceOp(core::StatsOp{});
    case OpKind::kPing:
      return core::ServiceOp(core::PingOp{});
    case OpKind::kCompose: {
      core::ComposeRequest c;
      core::Result<std::vector<core::RotationRep>> reps = RepsFromWire(u.compose.rotations, "compose: 'rotations'");
      if (!reps) return std::move(reps).error();
      core::Result<core::RepOutput> out = OutputFromWire(u.compose.output, "compose");
      if (!out) return std::move(out).error();
      c.rotations = std::move(*reps);
      c.output = std::move(*out);
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kInverse: {
      core::InverseRequest c;
      core::Result<core::RotationRep> rep = RepFromWire(u.inverse.rotation, "inverse: 'rotation'");
      if (!rep) return std::move(rep).error();
      core::Result<core::RepOutput> out = OutputFromWire(u.inverse.output, "inverse");
      if (!out) return std::move(out).error();
      c.rotation = std::move(*rep);
      c.output = std::move(*out);
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kApply: {
      core::ApplyRequest c;
      core::Result<core::RotationRep> rep = RepFromWire(u.apply.rotation, "apply: 'rotation'");
      if (!rep) return std::move(rep).error();
      c.rotation = std::move(*rep);
      c.vectors.reserve(u.apply.vectors._length);
      for (std::uint32_t i = 0; i < u.apply.vectors._length; ++i) c.vectors.push_back(Vec(u.apply.vectors._buffer[i]));
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kSlerp: {
      core::SlerpRequest c;
      core::Result<core::RotationRep> a = RepFromWire(u.slerp.a, "slerp: 'a'");
      if (!a) return std::move(a).error();
      core::Result<core::RotationRep> b = RepFromWire(u.slerp.b, "slerp: 'b'");
      if (!b) return std::move(b).error();
      core::Result<core::RepOutput> out = OutputFromWire(u.slerp.output, "slerp");
      if (!out) return std::move(out).error();
      c.a = std::move(*a);
      c.b = std::move(*b);
      c.t = NumbersFromWire(u.slerp.t);
      c.output = std::move(*out);
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kAngle: {
      core::AngleRequest c;
      core::Result<core::RotationRep> a = RepFromWire(u.angle.a, "angle: 'a'");
      if (!a) return std::move(a).error();
      core::Result<core::RotationRep> b = RepFromWire(u.angle.b, "angle: 'b'");
      if (!b) return std::move(b).error();
      c.a = std::move(*a);
      c.b = std::move(*b);
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kMean: {
      core::MeanRequest c;
      core::Result<std::vector<core::RotationRep>> reps = RepsFromWire(u.mean.rotations, "mean: 'rotations'");
      if (!reps) return std::move(reps).error();
      core::Result<core::RepOutput> out = OutputFromWire(u.mean.output, "mean");
      if (!out) return std::move(out).error();
      c.rotations = std::move(*reps);
      if (u.mean.weights._length > 0) c.weights = NumbersFromWire(u.mean.weights._buffer[0].values);
      c.output = std::move(*out);
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kComposePoses: {
      core::ComposePosesRequest c;
      c.poses.reserve(u.compose_poses.poses._length);
      for (std::uint32_t i = 0; i < u.compose_poses.poses._length; ++i) {
        core::Result<core::PoseRep> pose = PoseFromWire(u.compose_poses.poses._buffer[i], "compose: 'poses'");
        if (!pose) return std::move(pose).error();
        c.poses.push_back(std::move(*pose));
      }
      core::Result<core::RepOutput> out = OutputFromWire(u.compose_poses.output, "compose");
      if (!out) return std::move(out).error();
      c.output = std::move(*out);
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kInversePose: {
      core::InversePoseRequest c;
      core::Result<core::PoseRep> pose = PoseFromWire(u.inverse_pose.pose, "inverse: 'pose'");
      if (!pose) return std::move(pose).error();
      core::Result<core::RepOutput> out = OutputFromWire(u.inverse_pose.output, "inverse");
      if (!out) return std::move(out).error();
      c.pose = std::move(*pose);
      c.output = std::move(*out);
      return core::ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kInterpolate: {
      core::InterpolateRequest c;
      core::Result<core::PoseRep> a = PoseFromWire(u.interpolate.a, "interpolate: 'a'");
      if (!a) return std::move(a).error();
      core::Result<core::PoseRep> b = PoseFromWire(u.interpolate.b, "interpolate: 'b'");
      if (!b) return std::move(b).error();
      core::Result<core::RepOutput> out = OutputFromWire(u.interpolate.output, "interpolate");
      if (!out) return std::move(out).error();
      c.a = std::move(*a);
      c.b = std::move(*b);
      c.t = NumbersFromWire(u.interpolate.t);
      c.output = std::move(*out);
      return core::ServiceOp(core::Request(std::move(c)));
    }
  }
  return core::InvalidArgument("unknown op kind " + std::to_string(op._d));
}

WireRequest::WireRequest(const Guid128& client, std::uint64_t seq, std::span<const core::ServiceOp> ops) {
  ops_.Reserve(ops.size());
  for (const core::ServiceOp& sop : ops) {
    framegraph_wire_Op& op = ops_.Add();
    op._d = static_cast<std::uint32_t>(KindOf(sop));
    auto& op_union = op._u;
    const auto fill_query = [this](const core::TransformQuery& q, framegraph_wire_QueryArgs& args) {
      args.target = Borrow(q.target);
      args.source = Borrow(q.source);
      args.time = T(q.time);
      framegraph_wire_TimeTravelArgs* travel = nullptr;
      if (q.time_travel) {
        travel = &time_travel_.AddReserving(ops_.capacity());  // at most one per op
        travel->source_time = T(q.time_travel->source_time);
        travel->fixed_frame = Borrow(q.time_travel->fixed);
      }
      BorrowOne(args.time_travel, travel);
    };
    struct Fill {
      WireRequest& self;
      decltype(op_union)& u;
      const decltype(fill_query)& query;
      static framegraph_wire_RepOutput Output(const core::RepOutput& o) {
        return {static_cast<std::uint32_t>(o.to), Borrow(o.sequence), o.degrees};
      }
      static framegraph_wire_RepPose Pose(const core::PoseRep& p) { return {Vec(p.translation), RepToWire(p.rotation)}; }
      void Reps(dds_sequence_framegraph_wire_RotationRep& seq, const std::vector<core::RotationRep>& reps) const {
        auto& buffer = self.reps_.emplace_back();
        buffer.reserve(reps.size());
        for (const core::RotationRep& r : reps) buffer.push_back(RepToWire(r));
        BorrowAll(seq, buffer);
      }
      void Numbers(dds_sequence_double& seq, const std::vector<double>& numbers) const {
        auto& buffer = self.numbers_.emplace_back(numbers);
        BorrowAll(seq, buffer);
      }
      void operator()(const core::Request& r) const { std::visit(*this, r); }
      void operator()(const core::SetRequest& r) const {
        u.set_transform.parent = Borrow(r.parent);
        u.set_transform.child = Borrow(r.child);
        u.set_transform.stamp = ToWire(r.stamp);
        u.set_transform.is_static = r.is_static;
        u.set_transform.X_parent_child.translation = Vec(r.p_PoCo_P);
        u.set_transform.X_parent_child.rotation = Quat(r.q_PC);
        u.set_transform.authority = Borrow(r.authority);
      }
      void operator()(const core::LookupRequest& r) const { query(r.query, u.lookup); }
      void operator()(const core::CanTransformRequest& r) const { query(r.query, u.can_transform); }
      void operator()(const core::TransformPointRequest& r) const {
        if (const auto* p = std::get_if<Eigen::Vector3d>(&r.input)) {
          query(r.query, u.transform_point.query);
          u.transform_point.point = Vec(*p);
        } else {
          const auto& pose = std::get<core::PoseInput>(r.input);
          query(r.query, u.transform_pose.query);
          u.transform_pose.pose.translation = Vec(pose.position);
          u.transform_pose.pose.rotation = Quat(pose.orientation);
        }
      }
      void operator()(const core::FramesRequest&) const {}
      void operator()(const core::ConvertRequest& r) const {
        u.convert.from = RepToWire(r.from);
        u.convert.to_kind = static_cast<std::uint32_t>(r.to);
        u.convert.euler_sequence = Borrow(r.sequence);
        u.convert.degrees = r.degrees;
      }
      void operator()(const core::ComposeRequest& r) const {
        Reps(u.compose.rotations, r.rotations);
        u.compose.output = Output(r.output);
      }
      void operator()(const core::InverseRequest& r) const {
        u.inverse.rotation = RepToWire(r.rotation);
        u.inverse.output = Output(r.output);
      }
      void operator()(const core::ApplyRequest& r) const {
        u.apply.rotation = RepToWire(r.rotation);
        auto& buffer = self.vectors_.emplace_back();
        buffer.reserve(r.vectors.size());
        for (const Eigen::Vector3d& v : r.vectors) buffer.push_back(Vec(v));
        BorrowAll(u.apply.vectors, buffer);
      }
      void operator()(const core::SlerpRequest& r) const {
        u.slerp.a = RepToWire(r.a);
        u.slerp.b = RepToWire(r.b);
        Numbers(u.slerp.t, r.t);
        u.slerp.output = Output(r.output);
      }
      void operator()(const core::AngleRequest& r) const {
        u.angle.a = RepToWire(r.a);
        u.angle.b = RepToWire(r.b);
      }
      void operator()(const core::MeanRequest& r) const {
        Reps(u.mean.rotations, r.rotations);
        framegraph_wire_MeanWeights* weights = nullptr;
        if (r.weights) {
          weights = &self.weights_.AddReserving(self.ops_.capacity());  // at most one per op
          Numbers(weights->values, *r.weights);
        }
        BorrowOne(u.mean.weights, weights);
        u.mean.output = Output(r.output);
      }
      void operator()(const core::ComposePosesRequest& r) const {
        auto& buffer = self.poses_.emplace_back();
        buffer.reserve(r.poses.size());
        for (const core::PoseRep& p : r.poses) buffer.push_back(Pose(p));
        BorrowAll(u.compose_poses.poses, buffer);
        u.compose_poses.output = Output(r.output);
      }
      void operator()(const core::InversePoseRequest& r) const {
        u.inverse_pose.pose = Pose(r.pose);
        u.inverse_pose.output = Output(r.output);
      }
      void operator()(const core::InterpolateRequest& r) const {
        u.interpolate.a = Pose(r.a);
        u.interpolate.b = Pose(r.b);
        Numbers(u.interpolate.t, r.t);
        u.interpolate.output = Output(r.output);
      }
      void operator()(const core::WaitOp& w) const {
        query(w.query, u.wait_for_transform.query);
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(w.timeout).count();
        u.wait_for_transform.timeout_ms = static_cast<std::uint32_t>(ms);  // CheckWireLimits bounded it
      }
      void operator()(const core::GraphOp&) const {}
      void operator()(const core::CreateStreamOp& c) const {
        u.create_stream = {Borrow(c.name), Borrow(c.target), Borrow(c.source), c.rate_hz};
      }
      void operator()(const core::DeleteStreamOp& d) const { u.delete_stream.stream_name = Borrow(d.name); }
      void operator()(const core::StatsOp&) const {}
      void operator()(const core::PingOp&) const {}
    };
    std::visit(Fill{*this, op_union, fill_query}, sop);
  }
  request_.header = {client.hi, client.lo, seq};
  BorrowAll(request_.ops, ops_);
}

// ---- results ---------------------------------------------------------------------------------
ResultShape ShapeOf(const core::ServiceResult& result) {
  struct Shape {
    ResultShape operator()(const core::Reply& reply) const {
      struct ReplyShape {
        ResultShape operator()(const core::Error&) const { return ResultShape::kError; }
        ResultShape operator()(const core::SetReply&) const { return ResultShape::kSet; }
        ResultShape operator()(const core::LookupReply&) const { return ResultShape::kLookup; }
        ResultShape operator()(const core::CanTransformReply&) const { return ResultShape::kCanTransform; }
        ResultShape operator()(const core::TransformPointReply& p) const {
          return std::holds_alternative<core::PoseOutput>(p.output) ? ResultShape::kPose : ResultShape::kPoint;
        }
        ResultShape operator()(const core::FramesReply&) const { return ResultShape::kFrames; }
        ResultShape operator()(const core::ConvertReply&) const { return ResultShape::kConvert; }
        ResultShape operator()(const core::RotationListReply&) const { return ResultShape::kRotations; }
        ResultShape operator()(const core::VectorsReply&) const { return ResultShape::kVectors; }
        ResultShape operator()(const core::AngleReply&) const { return ResultShape::kAngle; }
        ResultShape operator()(const core::PoseReply&) const { return ResultShape::kAlgebraPose; }
        ResultShape operator()(const core::PoseListReply&) const { return ResultShape::kAlgebraPoses; }
      };
      return std::visit(ReplyShape{}, reply);
    }
    ResultShape operator()(const core::GraphResult&) const { return ResultShape::kGraph; }
    ResultShape operator()(const core::StatsResult&) const { return ResultShape::kStats; }
    ResultShape operator()(const core::StreamResult&) const { return ResultShape::kStream; }
    ResultShape operator()(const core::PongResult&) const { return ResultShape::kPong; }
  };
  return std::visit(Shape{}, result);
}

core::ServiceResult FromWire(const framegraph_wire_ResultBody& body) {
  const auto& u = body._u;
  switch (static_cast<ResultShape>(body._d)) {
    case ResultShape::kError:
      return core::Reply(ErrorFromWire(u.error));
    case ResultShape::kSet:
      return core::Reply(core::SetReply{});
    case ResultShape::kLookup:
      return core::Reply(LookupFromWire(u.lookup));
    case ResultShape::kCanTransform: {
      core::CanTransformReply c;
      if (u.can_transform.reason._length > 0) c.reason = ErrorFromWire(u.can_transform.reason._buffer[0]);
      return core::Reply(std::move(c));
    }
    case ResultShape::kPoint:
      return core::Reply(core::TransformPointReply{FromWire(u.point.stamp), Vec(u.point.point)});
    case ResultShape::kPose: {
      const core::RigidTransform X = TransformFromWire(u.pose.pose);
      return core::Reply(
          core::TransformPointReply{FromWire(u.pose.stamp), core::PoseOutput{X.translation(), X.rotation()}});
    }
    case ResultShape::kFrames:
      return core::Reply(FramesFromWire(u.frames));
    case ResultShape::kConvert: {
      core::Result<core::RotationRep> rep = RepFromWire(u.convert.result, "convert reply");
      if (!rep) return core::Reply(ParseError(rep.error().message));
      return core::Reply(core::ConvertReply{std::move(*rep), u.convert.gimbal_lock});
    }
    case ResultShape::kGraph:
      return core::GraphResult{Own(u.graph.text)};
    case ResultShape::kStats:
      return core::StatsResult{FromWire(u.server_stats)};
    case ResultShape::kStream:
      return core::StreamResult{};
    case ResultShape::kPong:
      return core::PongResult{};
    case ResultShape::kRotations: {
      core::RotationListReply r;
      r.results.reserve(u.rotations.results._length);
      for (std::uint32_t i = 0; i < u.rotations.results._length; ++i) {
        core::Result<core::ConvertReply> c = ConvertFromWire(u.rotations.results._buffer[i], "slerp reply");
        if (!c) return core::Reply(ParseError(c.error().message));
        r.results.push_back(std::move(*c));
      }
      return core::Reply(std::move(r));
    }
    case ResultShape::kVectors: {
      core::VectorsReply r;
      r.vectors.reserve(u.vectors.vectors._length);
      for (std::uint32_t i = 0; i < u.vectors.vectors._length; ++i) r.vectors.push_back(Vec(u.vectors.vectors._buffer[i]));
      return core::Reply(std::move(r));
    }
    case ResultShape::kAngle:
      return core::Reply(core::AngleReply{u.angle.angle_rad});
    case ResultShape::kAlgebraPose: {
      core::Result<core::PoseResult> p = PoseResultFromWire(u.algebra_pose, "pose reply");
      if (!p) return core::Reply(ParseError(p.error().message));
      return core::Reply(core::PoseReply{std::move(*p)});
    }
    case ResultShape::kAlgebraPoses: {
      core::PoseListReply r;
      r.poses.reserve(u.algebra_poses.poses._length);
      for (std::uint32_t i = 0; i < u.algebra_poses.poses._length; ++i) {
        core::Result<core::PoseResult> p = PoseResultFromWire(u.algebra_poses.poses._buffer[i], "interpolate reply");
        if (!p) return core::Reply(ParseError(p.error().message));
        r.poses.push_back(std::move(*p));
      }
      return core::Reply(std::move(r));
    }
  }
  return core::Reply(ParseError("unknown result shape " + std::to_string(body._d)));
}

std::size_t WireSize(const core::ServiceResult& result) {
  // Fixed parts are small; only strings and sequences can make a reply large.
  constexpr std::size_t kFixed = 96;
  const auto text = [](const std::string& s) { return 8 + s.size(); };
  struct Size {
    decltype(text)& t;
    std::size_t operator()(const core::Reply& reply) const { return std::visit(*this, reply); }
    std::size_t operator()(const core::Error& e) const { return t(e.message); }
    std::size_t operator()(const core::SetReply&) const { return 0; }
    std::size_t operator()(const core::LookupReply&) const { return 0; }
    std::size_t operator()(const core::CanTransformReply& c) const { return c.reason ? t(c.reason->message) : 0; }
    std::size_t operator()(const core::TransformPointReply&) const { return 0; }
    std::size_t operator()(const core::FramesReply& f) const {
      std::size_t n = 0;
      for (const core::FrameInfo& info : f.frames) n += 48 + t(info.name) + t(info.parent) + t(info.authority);
      return n;
    }
    // A result rotation is at most a matrix (72 bytes) or an Euler rep with its sequence; 96 each
    // covers every kind with its discriminator and flag.
    std::size_t operator()(const core::ConvertReply&) const { return 0; }
    std::size_t operator()(const core::RotationListReply& r) const { return 96 * r.results.size(); }
    std::size_t operator()(const core::VectorsReply& r) const { return 24 * r.vectors.size(); }
    std::size_t operator()(const core::AngleReply&) const { return 0; }
    std::size_t operator()(const core::PoseReply&) const { return 0; }
    std::size_t operator()(const core::PoseListReply& r) const { return 120 * r.poses.size(); }
    std::size_t operator()(const core::GraphResult& g) const { return t(g.dot); }
    std::size_t operator()(const core::StatsResult& s) const { return t(s.stats.server_id); }
    std::size_t operator()(const core::StreamResult&) const { return 0; }
    std::size_t operator()(const core::PongResult&) const { return 0; }
  };
  return kFixed + std::visit(Size{text}, result);
}

WireReply::WireReply(const Guid128& client, std::uint64_t seq, std::span<const core::ServiceResult> results) {
  results_.Reserve(results.size());
  for (const core::ServiceResult& res : results) {
    framegraph_wire_ResultBody& body = results_.Add();
    body._d = static_cast<std::uint32_t>(ShapeOf(res));
    struct Fill {
      WireReply& self;
      framegraph_wire_ResultBody& body;
      void operator()(const core::Reply& reply) const { std::visit(*this, reply); }
      void operator()(const core::Error& e) const { body._u.error = ErrorToWire(e); }
      void operator()(const core::SetReply&) const {}
      void operator()(const core::LookupReply& l) const {
        body._u.lookup = {ToWire(l.transform.stamp), Xform(l.transform.X_target_source)};
      }
      void operator()(const core::CanTransformReply& c) const {
        framegraph_wire_ErrorInfo* reason = nullptr;
        if (c.reason) {
          reason = &self.reasons_.AddReserving(self.results_.capacity());  // at most one per result
          *reason = ErrorToWire(*c.reason);
        }
        BorrowOne(body._u.can_transform.reason, reason);
      }
      void operator()(const core::TransformPointReply& p) const {
        if (const auto* point = std::get_if<Eigen::Vector3d>(&p.output)) {
          body._u.point = {ToWire(p.stamp), Vec(*point)};
        } else {
          const auto& pose = std::get<core::PoseOutput>(p.output);
          body._u.pose = {ToWire(p.stamp), {Vec(pose.position), Quat(pose.orientation)}};
        }
      }
      void operator()(const core::FramesReply& f) const {
        auto& entries = self.frames_.emplace_back();
        entries.reserve(f.frames.size());
        for (const core::FrameInfo& info : f.frames) {
          entries.push_back({Borrow(info.name), Borrow(info.parent), info.is_static, ToWire(info.latest_stamp),
                             ToWire(info.oldest_stamp), static_cast<std::uint32_t>(info.sample_count),
                             Borrow(info.authority)});
        }
        BorrowAll(body._u.frames.frames, entries);
      }
      void operator()(const core::ConvertReply& c) const { body._u.convert = {RepToWire(c.result), c.gimbal_lock}; }
      void operator()(const core::RotationListReply& r) const {
        auto& buffer = self.rotations_.emplace_back();
        buffer.reserve(r.results.size());
        for (const core::ConvertReply& c : r.results) buffer.push_back({RepToWire(c.result), c.gimbal_lock});
        BorrowAll(body._u.rotations.results, buffer);
      }
      void operator()(const core::VectorsReply& r) const {
        auto& buffer = self.vectors_.emplace_back();
        buffer.reserve(r.vectors.size());
        for (const Eigen::Vector3d& v : r.vectors) buffer.push_back(Vec(v));
        BorrowAll(body._u.vectors.vectors, buffer);
      }
      void operator()(const core::AngleReply& r) const { body._u.angle.angle_rad = r.angle_rad; }
      static framegraph_wire_PoseRepResult Pose(const core::PoseResult& p) {
        return {Vec(p.translation), {RepToWire(p.rotation.result), p.rotation.gimbal_lock}};
      }
      void operator()(const core::PoseReply& r) const { body._u.algebra_pose = Pose(r.pose); }
      void operator()(const core::PoseListReply& r) const {
        auto& buffer = self.poses_.emplace_back();
        buffer.reserve(r.poses.size());
        for (const core::PoseResult& p : r.poses) buffer.push_back(Pose(p));
        BorrowAll(body._u.algebra_poses.poses, buffer);
      }
      void operator()(const core::GraphResult& g) const { body._u.graph.text = Borrow(g.dot); }
      void operator()(const core::StatsResult& s) const { body._u.server_stats = ToWire(s.stats); }
      void operator()(const core::StreamResult&) const {}
      void operator()(const core::PongResult&) const {}
    };
    std::visit(Fill{*this, body}, res);
  }
  reply_.client_hi = client.hi;
  reply_.client_lo = client.lo;
  reply_.seq = seq;
  BorrowAll(reply_.results, results_);
}

// ---- stats -----------------------------------------------------------------------------------
core::StatsSnapshot FromWire(const framegraph_wire_Stats& s) {
  core::StatsSnapshot o;
  o.server_id = Own(s.server_id);
  o.stamp = FromWire(s.stamp);
  CopyStatsCounters(s, o);
  return o;
}

framegraph_wire_Stats ToWire(const core::StatsSnapshot& o) {
  framegraph_wire_Stats s{};
  s.server_id = Borrow(o.server_id);
  s.stamp = ToWire(o.stamp);
  CopyStatsCounters(o, s);
  return s;
}

// ---- pose streams ----------------------------------------------------------------------------
core::PoseStreamSample FromWire(const framegraph_wire_PoseSample& s) {
  core::PoseStreamSample out;
  out.stream = Own(s.stream_name);
  out.target = Own(s.target);
  out.source = Own(s.source);
  out.stamp = FromWire(s.stamp);
  out.X_target_source = TransformFromWire(s.X_target_source);
  out.seq = s.seq;
  return out;
}

framegraph_wire_PoseSample ToWire(const core::PoseStreamSample& s) {
  framegraph_wire_PoseSample w{};
  w.stream_name = Borrow(s.stream);
  w.target = Borrow(s.target);
  w.source = Borrow(s.source);
  w.stamp = ToWire(s.stamp);
  w.X_target_source = Xform(s.X_target_source);
  w.seq = s.seq;
  return w;
}

framegraph_wire_PoseSample PoseStreamKey(const std::string& name) {
  framegraph_wire_PoseSample key{};
  key.stream_name = Borrow(name);
  key.target = key.source = Borrow(name);  // not part of the key, but must not be null
  return key;
}

std::string_view StreamNameOf(const framegraph_wire_PoseSample& sample) {
  return sample.stream_name != nullptr ? std::string_view(sample.stream_name) : std::string_view();
}

}  // namespace framegraph::transport
