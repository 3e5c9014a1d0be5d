#include "framegraph/transport/wire_mapping.h"

#include <cmath>
#include <string>

namespace framegraph::transport {
namespace {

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

core::RotationRep RepFromWire(const framegraph_wire_RotationRep& r, bool* ok) {
  *ok = true;
  switch (r._d) {
    case 0:
      return core::QuaternionRep{Quat(r._u.quaternion)};
    case 1: {
      const auto& m = r._u.matrix;
      core::MatrixRep rep;
      rep.rows = {{{m.r00, m.r01, m.r02}, {m.r10, m.r11, m.r12}, {m.r20, m.r21, m.r22}}};
      return rep;
    }
    case 2: {
      const auto& e = r._u.euler;
      return core::EulerRep{Own(e.euler_sequence), {e.a1, e.a2, e.a3}, e.degrees};
    }
    case 3:
      return core::RpyRep{r._u.rpy.roll, r._u.rpy.pitch, r._u.rpy.yaw, r._u.rpy.degrees};
    case 4:
      return core::AxisAngleRep{Vec(r._u.axis_angle.axis), r._u.axis_angle.angle, r._u.axis_angle.degrees};
    case 5:
      return core::RotationVectorRep{Vec(r._u.rotation_vector)};
    default:
      *ok = false;
      return core::QuaternionRep{};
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
        } else {
          r._u.rotation_vector = Vec(v.rotation_vector);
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

core::Error ErrorFromWire(const framegraph_wire_ErrorInfo& e) {
  core::Error error;
  error.code = e.code >= 1 && e.code <= 6 ? static_cast<core::ErrorCode>(e.code - 1) : core::ErrorCode::kParse;
  error.message = Own(e.message);
  error.extrapolation = e.extrapolation <= 3 ? static_cast<core::ExtrapolationKind>(e.extrapolation)
                                             : core::ExtrapolationKind::kNone;
  return error;
}

framegraph_wire_ErrorInfo ErrorToWire(const core::Error& e) {
  return {static_cast<std::uint32_t>(e.code) + 1, Borrow(e.message), static_cast<std::uint32_t>(e.extrapolation)};
}

}  // namespace

core::TimePoint FromWire(const framegraph_wire_TimeValue& t) { return TimeFrom(t); }
framegraph_wire_TimeValue ToWire(core::TimePoint t) { return TimeTo<framegraph_wire_TimeValue>(t); }
core::TimePoint FromRos(const builtin_interfaces_msg_dds__Time_& t) { return TimeFrom(t); }
builtin_interfaces_msg_dds__Time_ ToRos(core::TimePoint t) { return TimeTo<builtin_interfaces_msg_dds__Time_>(t); }

std::uint32_t ToWire(core::ErrorCode code) { return static_cast<std::uint32_t>(code) + 1; }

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

bool IsBatchable(const ServiceOp& op) { return std::holds_alternative<core::Request>(op); }

core::Result<ServiceOp> FromWire(const framegraph_wire_Op& op) {
  const auto& u = op._u;
  switch (static_cast<OpKind>(op._d)) {
    case OpKind::kSet: {
      core::SetRequest s;
      s.parent = Own(u.set.parent);
      s.child = Own(u.set.child);
      s.stamp = FromWire(u.set.stamp);
      s.is_static = u.set.is_static;
      s.p_PoCo_P = Vec(u.set.X_parent_child.translation);
      s.q_PC = Quat(u.set.X_parent_child.rotation);
      s.authority = Own(u.set.authority);
      return ServiceOp(core::Request(std::move(s)));
    }
    case OpKind::kLookup:
      return ServiceOp(core::Request(core::LookupRequest{QueryFromWire(u.lookup)}));
    case OpKind::kCanTransform:
      return ServiceOp(core::Request(core::CanTransformRequest{QueryFromWire(u.can_transform)}));
    case OpKind::kTransformPoint:
      return ServiceOp(core::Request(
          core::TransformPointRequest{QueryFromWire(u.transform_point.query), Vec(u.transform_point.point)}));
    case OpKind::kTransformPose: {
      const auto& pose = u.transform_pose.pose;
      return ServiceOp(core::Request(core::TransformPointRequest{
          QueryFromWire(u.transform_pose.query), core::PoseInput{Vec(pose.translation), Quat(pose.rotation)}}));
    }
    case OpKind::kFrames:
      return ServiceOp(core::Request(core::FramesRequest{}));
    case OpKind::kConvert: {
      const auto& args = u.convert;
      bool ok = false;
      core::ConvertRequest c;
      c.from = RepFromWire(args.from, &ok);
      if (!ok) return core::InvalidArgument("convert: unknown 'from' representation kind " + std::to_string(args.from._d));
      if (args.to_kind > 5) return core::InvalidArgument("convert: unknown 'to' kind " + std::to_string(args.to_kind));
      c.to = static_cast<core::RotationKind>(args.to_kind);
      c.sequence = Own(args.euler_sequence);
      c.degrees = args.degrees;
      return ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kWaitForTransform: {
      WaitOp w;
      w.query = QueryFromWire(u.wait_for_transform.query);
      if (w.query.time_travel) return core::InvalidArgument("wait_for_transform: time travel is not supported");
      w.timeout = std::chrono::milliseconds(u.wait_for_transform.timeout_ms);
      return ServiceOp(std::move(w));
    }
    case OpKind::kGraph:
      return ServiceOp(GraphOp{});
    case OpKind::kCreateStream: {
      const auto& args = u.create_stream;
      if (!std::isfinite(args.rate_hz) || args.rate_hz < 0 || args.rate_hz > 1000) {
        return core::InvalidArgument("create_stream: rate_hz must be in [0, 1000], got " + std::to_string(args.rate_hz));
      }
      return ServiceOp(CreateStreamOp{Own(args.stream_name), Own(args.target), Own(args.source), args.rate_hz});
    }
    case OpKind::kDeleteStream:
      return ServiceOp(DeleteStreamOp{Own(u.delete_stream.stream_name)});
    case OpKind::kStats:
      return ServiceOp(StatsOp{});
    case OpKind::kPing:
      return ServiceOp(PingOp{});
  }
  return core::InvalidArgument("unknown op kind " + std::to_string(op._d));
}

namespace {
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
}
}  // namespace

StatsSnapshot FromWire(const framegraph_wire_Stats& s) {
  StatsSnapshot o;
  o.server_id = Own(s.server_id);
  o.stamp = FromWire(s.stamp);
  CopyStatsCounters(s, o);
  return o;
}

framegraph_wire_Stats ToWire(const StatsSnapshot& o) {
  framegraph_wire_Stats s{};
  s.server_id = Borrow(o.server_id);
  s.stamp = ToWire(o.stamp);
  CopyStatsCounters(o, s);
  return s;
}

namespace {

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

core::Error UnknownResult(std::uint32_t kind, std::uint32_t shape) {
  return core::Error{core::ErrorCode::kParse,
                     "unknown result shape " + std::to_string(shape) + " for result kind " + std::to_string(kind),
                     core::ExtrapolationKind::kNone};
}

}  // namespace

ServiceResult FromWire(const framegraph_wire_OpResult& r) {
  ServiceResult out;
  if (r.kind != 0 && (r.kind < static_cast<std::uint32_t>(ResultKind::kWait) ||
                      r.kind > static_cast<std::uint32_t>(ResultKind::kPong))) {
    out.reply = core::Error{core::ErrorCode::kParse, "unknown result kind " + std::to_string(r.kind),
                            core::ExtrapolationKind::kNone};
    return out;
  }
  out.kind = static_cast<ResultKind>(r.kind);
  const auto& u = r.body._u;
  switch (static_cast<ResultShape>(r.body._d)) {
    case ResultShape::kError:
      out.reply = ErrorFromWire(u.error);
      return out;
    case ResultShape::kDone:
      out.reply = core::SetReply{};
      return out;
    case ResultShape::kLookup:
      out.reply = LookupFromWire(u.lookup);
      return out;
    case ResultShape::kCanTransform: {
      core::CanTransformReply c;
      if (u.can_transform.reason._length > 0) c.reason = ErrorFromWire(u.can_transform.reason._buffer[0]);
      out.reply = std::move(c);
      return out;
    }
    case ResultShape::kPoint:
      out.reply = core::TransformPointReply{FromWire(u.point.stamp), Vec(u.point.point)};
      return out;
    case ResultShape::kPose: {
      const core::RigidTransform X = TransformFromWire(u.pose.pose);
      out.reply = core::TransformPointReply{FromWire(u.pose.stamp), core::PoseOutput{X.translation(), X.rotation()}};
      return out;
    }
    case ResultShape::kFrames:
      out.reply = FramesFromWire(u.frames);
      return out;
    case ResultShape::kConvert: {
      bool ok = false;
      out.reply = core::ConvertReply{RepFromWire(u.convert.result, &ok), u.convert.gimbal_lock};
      if (!ok) out.reply = core::Error{core::ErrorCode::kParse, "convert reply: unknown representation kind",
                                       core::ExtrapolationKind::kNone};
      return out;
    }
    case ResultShape::kGraph:
      out.reply = core::SetReply{};
      out.text = Own(u.graph.text);
      return out;
    case ResultShape::kStats:
      out.reply = core::SetReply{};
      out.stats = FromWire(u.stats);
      return out;
  }
  out.reply = UnknownResult(r.kind, r.body._d);
  return out;
}

// ---------------------------------------------------------------------------------------------
WireRequest::WireRequest(const Guid128& client, std::uint64_t seq, std::span<const ServiceOp> ops) {
  ops_.reserve(ops.size());
  // Reserved up front: ops_ point into these, so they must never reallocate.
  time_travel_.reserve(ops.size());
  for (const ServiceOp& sop : ops) {
    framegraph_wire_Op& op = ops_.emplace_back();
    op = framegraph_wire_Op{};
    auto& u = op._u;
    const auto query = [this](const core::TransformQuery& q, framegraph_wire_QueryArgs& args) {
      args.target = Borrow(q.target);
      args.source = Borrow(q.source);
      args.time = T(q.time);
      framegraph_wire_TimeTravelArgs* travel = nullptr;
      if (q.time_travel) {
        travel = &time_travel_.emplace_back();
        travel->source_time = T(q.time_travel->source_time);
        travel->fixed_frame = Borrow(q.time_travel->fixed);
      }
      BorrowOne(args.time_travel, travel);
    };
    const auto kind = [&op](OpKind k) { op._d = static_cast<std::uint32_t>(k); };
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, core::Request>) {
            std::visit(
                [&](const auto& r) {
                  using R = std::decay_t<decltype(r)>;
                  if constexpr (std::is_same_v<R, core::SetRequest>) {
                    kind(OpKind::kSet);
                    u.set.parent = Borrow(r.parent);
                    u.set.child = Borrow(r.child);
                    u.set.stamp = ToWire(r.stamp);
                    u.set.is_static = r.is_static;
                    u.set.X_parent_child.translation = Vec(r.p_PoCo_P);
                    u.set.X_parent_child.rotation = Quat(r.q_PC);
                    u.set.authority = Borrow(r.authority);
                  } else if constexpr (std::is_same_v<R, core::LookupRequest>) {
                    kind(OpKind::kLookup);
                    query(r.query, u.lookup);
                  } else if constexpr (std::is_same_v<R, core::CanTransformRequest>) {
                    kind(OpKind::kCanTransform);
                    query(r.query, u.can_transform);
                  } else if constexpr (std::is_same_v<R, core::TransformPointRequest>) {
                    if (const auto* p = std::get_if<Eigen::Vector3d>(&r.input)) {
                      kind(OpKind::kTransformPoint);
                      query(r.query, u.transform_point.query);
                      u.transform_point.point = Vec(*p);
                    } else {
                      const auto& pose = std::get<core::PoseInput>(r.input);
                      kind(OpKind::kTransformPose);
                      query(r.query, u.transform_pose.query);
                      u.transform_pose.pose.translation = Vec(pose.position);
                      u.transform_pose.pose.rotation = Quat(pose.orientation);
                    }
                  } else if constexpr (std::is_same_v<R, core::FramesRequest>) {
                    kind(OpKind::kFrames);
                  } else if constexpr (std::is_same_v<R, core::ConvertRequest>) {
                    kind(OpKind::kConvert);
                    u.convert.from = RepToWire(r.from);
                    u.convert.to_kind = static_cast<std::uint32_t>(r.to);
                    u.convert.euler_sequence = Borrow(r.sequence);
                    u.convert.degrees = r.degrees;
                  }
                },
                v);
          } else if constexpr (std::is_same_v<T, WaitOp>) {
            kind(OpKind::kWaitForTransform);
            query(v.query, u.wait_for_transform.query);
            const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(v.timeout).count();
            u.wait_for_transform.timeout_ms = static_cast<std::uint32_t>(std::clamp<long long>(ms, 0, 0xFFFFFFFFll));
          } else if constexpr (std::is_same_v<T, GraphOp>) {
            kind(OpKind::kGraph);
          } else if constexpr (std::is_same_v<T, CreateStreamOp>) {
            kind(OpKind::kCreateStream);
            u.create_stream = {Borrow(v.name), Borrow(v.target), Borrow(v.source), v.rate_hz};
          } else if constexpr (std::is_same_v<T, DeleteStreamOp>) {
            kind(OpKind::kDeleteStream);
            u.delete_stream.stream_name = Borrow(v.name);
          } else if constexpr (std::is_same_v<T, StatsOp>) {
            kind(OpKind::kStats);
          } else {
            kind(OpKind::kPing);
          }
        },
        sop);
  }
  request_.header = {client.hi, client.lo, seq};
  request_.ops._length = request_.ops._maximum = static_cast<std::uint32_t>(ops_.size());
  request_.ops._buffer = ops_.data();
  request_.ops._release = false;
}

WireReply::WireReply(const Guid128& client, std::uint64_t seq, std::span<const ServiceResult> results) {
  results_.reserve(results.size());
  // Reserved up front: results_ point into these, so they must never reallocate.
  reasons_.reserve(results.size());
  for (const ServiceResult& res : results) {
    framegraph_wire_OpResult& r = results_.emplace_back();
    r = framegraph_wire_OpResult{};
    r.kind = static_cast<std::uint32_t>(res.kind);
    auto& body = r.body;
    const auto shape = [&body](ResultShape s) { body._d = static_cast<std::uint32_t>(s); };
    shape(ResultShape::kDone);
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, core::Error>) {
            shape(ResultShape::kError);
            body._u.error = ErrorToWire(v);
          } else if constexpr (std::is_same_v<T, core::LookupReply>) {
            shape(ResultShape::kLookup);
            body._u.lookup = {ToWire(v.transform.stamp), Xform(v.transform.X_target_source)};
          } else if constexpr (std::is_same_v<T, core::CanTransformReply>) {
            shape(ResultShape::kCanTransform);
            framegraph_wire_ErrorInfo* reason = nullptr;
            if (v.reason) reason = &reasons_.emplace_back(ErrorToWire(*v.reason));
            BorrowOne(body._u.can_transform.reason, reason);
          } else if constexpr (std::is_same_v<T, core::TransformPointReply>) {
            if (const auto* p = std::get_if<Eigen::Vector3d>(&v.output)) {
              shape(ResultShape::kPoint);
              body._u.point = {ToWire(v.stamp), Vec(*p)};
            } else {
              const auto& pose = std::get<core::PoseOutput>(v.output);
              shape(ResultShape::kPose);
              body._u.pose = {ToWire(v.stamp), {Vec(pose.position), Quat(pose.orientation)}};
            }
          } else if constexpr (std::is_same_v<T, core::FramesReply>) {
            shape(ResultShape::kFrames);
            auto& entries = frames_.emplace_back();
            entries.reserve(v.frames.size());
            for (const core::FrameInfo& f : v.frames) {
              entries.push_back({Borrow(f.name), Borrow(f.parent), f.is_static, ToWire(f.latest_stamp),
                                 ToWire(f.oldest_stamp), static_cast<std::uint32_t>(f.sample_count),
                                 Borrow(f.authority)});
            }
            auto& seq_field = body._u.frames.frames;
            seq_field._length = seq_field._maximum = static_cast<std::uint32_t>(entries.size());
            seq_field._buffer = entries.data();
            seq_field._release = false;
          } else if constexpr (std::is_same_v<T, core::ConvertReply>) {
            shape(ResultShape::kConvert);
            body._u.convert = {RepToWire(v.result), v.gimbal_lock};
          }
        },
        res.reply);
    // Service results that carry their payload beside a SetReply.
    if (body._d == static_cast<std::uint32_t>(ResultShape::kDone)) {
      if (res.kind == ResultKind::kGraph) {
        shape(ResultShape::kGraph);
        body._u.graph.text = Borrow(res.text);
      } else if (res.kind == ResultKind::kStats) {
        shape(ResultShape::kStats);
        body._u.stats = ToWire(res.stats);
      }
    }
  }
  reply_.client_hi = client.hi;
  reply_.client_lo = client.lo;
  reply_.seq = seq;
  reply_.results._length = reply_.results._maximum = static_cast<std::uint32_t>(results_.size());
  reply_.results._buffer = results_.data();
  reply_.results._release = false;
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
  batch_.transforms._length = batch_.transforms._maximum = static_cast<std::uint32_t>(items_.size());
  batch_.transforms._buffer = items_.data();
  batch_.transforms._release = false;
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
  message_.transforms._length = message_.transforms._maximum = static_cast<std::uint32_t>(items_.size());
  message_.transforms._buffer = items_.data();
  message_.transforms._release = false;
}

}  // namespace framegraph::transport
