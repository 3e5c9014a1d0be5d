#include "framegraph/transport/wire_mapping.h"

#include <cmath>
#include <string>

namespace framegraph::transport {
namespace {

constexpr std::int64_t kNsPerSec = 1'000'000'000;
char kEmpty[] = "";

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
  switch (r.kind) {
    case 0:
      return core::QuaternionRep{Quat(r.quaternion)};
    case 1: {
      const auto& m = r.matrix;
      core::MatrixRep rep;
      rep.rows = {{{m.r00, m.r01, m.r02}, {m.r10, m.r11, m.r12}, {m.r20, m.r21, m.r22}}};
      return rep;
    }
    case 2:
      return core::EulerRep{Own(r.euler.euler_sequence), {r.euler.a1, r.euler.a2, r.euler.a3}, r.euler.degrees};
    case 3:
      return core::RpyRep{r.rpy.roll, r.rpy.pitch, r.rpy.yaw, r.rpy.degrees};
    case 4:
      return core::AxisAngleRep{Vec(r.axis_angle.axis), r.axis_angle.angle, r.axis_angle.degrees};
    case 5:
      return core::RotationVectorRep{Vec(r.rotation_vector)};
    default:
      *ok = false;
      return core::QuaternionRep{};
  }
}

framegraph_wire_RotationRep RepToWire(const core::RotationRep& rep) {
  framegraph_wire_RotationRep r{};
  r.kind = static_cast<std::uint32_t>(rep.index());
  r.euler.euler_sequence = kEmpty;
  std::visit(
      [&r](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, core::QuaternionRep>) {
          r.quaternion = Quat(v.q);
        } else if constexpr (std::is_same_v<T, core::MatrixRep>) {
          const auto& m = v.rows;
          r.matrix = {m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]};
        } else if constexpr (std::is_same_v<T, core::EulerRep>) {
          r.euler = {Borrow(v.sequence), v.angles[0], v.angles[1], v.angles[2], v.degrees};
        } else if constexpr (std::is_same_v<T, core::RpyRep>) {
          r.rpy = {v.roll, v.pitch, v.yaw, v.degrees};
        } else if constexpr (std::is_same_v<T, core::AxisAngleRep>) {
          r.axis_angle = {Vec(v.axis), v.angle, v.degrees};
        } else {
          r.rotation_vector = Vec(v.rotation_vector);
        }
      },
      rep);
  return r;
}

core::TimePoint T(const framegraph_wire_TimeValue& t) { return TimeFrom(t); }
framegraph_wire_TimeValue T(core::TimePoint t) { return TimeTo<framegraph_wire_TimeValue>(t); }

core::TransformQuery QueryFromWire(const framegraph_wire_Op& op) {
  core::TransformQuery q;
  q.target = Own(op.target);
  q.source = Own(op.source);
  q.time = T(op.time);
  if (op.time_travel) q.time_travel = core::TimeTravel{T(op.source_time), Own(op.fixed_frame)};
  return q;
}

void QueryToWire(const core::TransformQuery& q, framegraph_wire_Op& op) {
  op.target = Borrow(q.target);
  op.source = Borrow(q.source);
  op.time = T(q.time);
  if (q.time_travel) {
    op.time_travel = true;
    op.source_time = T(q.time_travel->source_time);
    op.fixed_frame = Borrow(q.time_travel->fixed);
  }
}

framegraph_wire_Op EmptyOp() {
  framegraph_wire_Op op{};
  op.target = op.source = op.fixed_frame = op.parent = op.child = op.authority = kEmpty;
  op.euler_sequence = op.stream_name = op.from.euler.euler_sequence = kEmpty;
  op.X_parent_child.rotation.w = 1;
  op.pose.rotation.w = 1;
  return op;
}

framegraph_wire_OpResult EmptyResult() {
  framegraph_wire_OpResult r{};
  r.error.message = kEmpty;
  r.text = kEmpty;
  r.result.euler.euler_sequence = kEmpty;
  r.stats.server_id = kEmpty;
  r.transform.rotation.w = 1;
  r.pose.rotation.w = 1;
  return r;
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
  switch (static_cast<OpKind>(op.kind)) {
    case OpKind::kSet: {
      core::SetRequest s;
      s.parent = Own(op.parent);
      s.child = Own(op.child);
      s.stamp = FromWire(op.stamp);
      s.is_static = op.is_static;
      s.p_PoCo_P = Vec(op.X_parent_child.translation);
      s.q_PC = Quat(op.X_parent_child.rotation);
      s.authority = Own(op.authority);
      return ServiceOp(core::Request(std::move(s)));
    }
    case OpKind::kLookup:
      return ServiceOp(core::Request(core::LookupRequest{QueryFromWire(op)}));
    case OpKind::kCanTransform:
      return ServiceOp(core::Request(core::CanTransformRequest{QueryFromWire(op)}));
    case OpKind::kTransformPoint:
      return ServiceOp(core::Request(core::TransformPointRequest{QueryFromWire(op), Vec(op.point)}));
    case OpKind::kTransformPose:
      return ServiceOp(core::Request(core::TransformPointRequest{
          QueryFromWire(op), core::PoseInput{Vec(op.pose.translation), Quat(op.pose.rotation)}}));
    case OpKind::kFrames:
      return ServiceOp(core::Request(core::FramesRequest{}));
    case OpKind::kConvert: {
      bool ok = false;
      core::ConvertRequest c;
      c.from = RepFromWire(op.from, &ok);
      if (!ok) return core::InvalidArgument("convert: unknown 'from' representation kind " + std::to_string(op.from.kind));
      if (op.to_kind > 5) return core::InvalidArgument("convert: unknown 'to' kind " + std::to_string(op.to_kind));
      c.to = static_cast<core::RotationKind>(op.to_kind);
      c.sequence = Own(op.euler_sequence);
      c.degrees = op.degrees;
      return ServiceOp(core::Request(std::move(c)));
    }
    case OpKind::kWaitForTransform: {
      WaitOp w;
      w.query = QueryFromWire(op);
      if (w.query.time_travel) return core::InvalidArgument("wait_for_transform: time travel is not supported");
      w.timeout = std::chrono::milliseconds(op.timeout_ms);
      return ServiceOp(std::move(w));
    }
    case OpKind::kGraph:
      return ServiceOp(GraphOp{});
    case OpKind::kCreateStream: {
      if (!std::isfinite(op.rate_hz) || op.rate_hz < 0 || op.rate_hz > 1000) {
        return core::InvalidArgument("create_stream: rate_hz must be in [0, 1000], got " + std::to_string(op.rate_hz));
      }
      return ServiceOp(CreateStreamOp{Own(op.stream_name), Own(op.target), Own(op.source), op.rate_hz});
    }
    case OpKind::kDeleteStream:
      return ServiceOp(DeleteStreamOp{Own(op.stream_name)});
    case OpKind::kStats:
      return ServiceOp(StatsOp{});
    case OpKind::kPing:
      return ServiceOp(PingOp{});
  }
  return core::InvalidArgument("unknown op kind " + std::to_string(op.kind));
}

StatsSnapshot FromWire(const framegraph_wire_Stats& s) {
  StatsSnapshot o;
  o.server_id = Own(s.server_id);
  o.stamp = FromWire(s.stamp);
  o.frames = s.frames;
  o.transforms_total = s.transforms_total;
  o.transforms_per_s = s.transforms_per_s;
  o.requests_total = s.requests_total;
  o.requests_per_s = s.requests_per_s;
  o.reply_latency_p50_us = s.reply_latency_p50_us;
  o.reply_latency_p99_us = s.reply_latency_p99_us;
  o.errors = s.errors;
  o.dropped_samples = s.dropped_samples;
  o.pose_streams = s.pose_streams;
  o.pose_failures = s.pose_failures;
  o.parked_requests = s.parked_requests;
  return o;
}

framegraph_wire_Stats ToWire(const StatsSnapshot& o) {
  framegraph_wire_Stats s{};
  s.server_id = Borrow(o.server_id);
  s.stamp = ToWire(o.stamp);
  s.frames = o.frames;
  s.transforms_total = o.transforms_total;
  s.transforms_per_s = o.transforms_per_s;
  s.requests_total = o.requests_total;
  s.requests_per_s = o.requests_per_s;
  s.reply_latency_p50_us = o.reply_latency_p50_us;
  s.reply_latency_p99_us = o.reply_latency_p99_us;
  s.errors = o.errors;
  s.dropped_samples = o.dropped_samples;
  s.pose_streams = o.pose_streams;
  s.pose_failures = o.pose_failures;
  s.parked_requests = o.parked_requests;
  return s;
}

ServiceResult FromWire(const framegraph_wire_OpResult& r) {
  ServiceResult out;
  if (r.kind == 0 || r.error.code != 0) {
    // can_transform's "not possible" is a success carrying its reason in `error`.
    if (r.kind == 3) {
      out.reply = core::CanTransformReply{ErrorFromWire(r.error)};
      return out;
    }
    out.kind = r.kind <= 6 ? ResultKind::kCore : static_cast<ResultKind>(r.kind);
    out.reply = ErrorFromWire(r.error);
    return out;
  }
  switch (r.kind) {
    case 1:
      out.reply = core::SetReply{};
      break;
    case 2:
      out.reply = core::LookupReply{core::StampedTransform{FromWire(r.stamp), TransformFromWire(r.transform)}};
      break;
    case 3:
      out.reply = core::CanTransformReply{};
      break;
    case 4: {
      core::TransformPointReply t;
      t.stamp = FromWire(r.stamp);
      if (r.has_pose) {
        const core::RigidTransform X = TransformFromWire(r.pose);
        t.output = core::PoseOutput{X.translation(), X.rotation()};
      } else {
        t.output = Vec(r.point);
      }
      out.reply = std::move(t);
      break;
    }
    case 5: {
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
      out.reply = std::move(f);
      break;
    }
    case 6: {
      bool ok = false;
      out.reply = core::ConvertReply{RepFromWire(r.result, &ok), r.gimbal_lock};
      if (!ok) out.reply = core::InvalidArgument("convert reply: unknown representation kind");
      break;
    }
    case 7:
      out.kind = ResultKind::kWait;
      out.reply = core::LookupReply{core::StampedTransform{FromWire(r.stamp), TransformFromWire(r.transform)}};
      break;
    case 8:
      out.kind = ResultKind::kGraph;
      out.reply = core::SetReply{};
      out.text = Own(r.text);
      break;
    case 10:
      out.kind = ResultKind::kStats;
      out.reply = core::SetReply{};
      out.stats = FromWire(r.stats);
      break;
    case 9:
    case 11:
      out.kind = static_cast<ResultKind>(r.kind);
      out.reply = core::SetReply{};
      break;
    default:
      out.reply = core::Error{core::ErrorCode::kParse, "unknown result kind " + std::to_string(r.kind),
                              core::ExtrapolationKind::kNone};
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
WireRequest::WireRequest(const Guid128& client, std::uint64_t seq, std::span<const ServiceOp> ops) {
  ops_.reserve(ops.size());
  for (const ServiceOp& sop : ops) {
    framegraph_wire_Op op = EmptyOp();
    std::visit(
        [&op](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, core::Request>) {
            std::visit(
                [&op](const auto& r) {
                  using R = std::decay_t<decltype(r)>;
                  if constexpr (std::is_same_v<R, core::SetRequest>) {
                    op.kind = static_cast<std::uint32_t>(OpKind::kSet);
                    op.parent = Borrow(r.parent);
                    op.child = Borrow(r.child);
                    op.stamp = ToWire(r.stamp);
                    op.is_static = r.is_static;
                    op.X_parent_child.translation = Vec(r.p_PoCo_P);
                    op.X_parent_child.rotation = Quat(r.q_PC);
                    op.authority = Borrow(r.authority);
                  } else if constexpr (std::is_same_v<R, core::LookupRequest>) {
                    op.kind = static_cast<std::uint32_t>(OpKind::kLookup);
                    QueryToWire(r.query, op);
                  } else if constexpr (std::is_same_v<R, core::CanTransformRequest>) {
                    op.kind = static_cast<std::uint32_t>(OpKind::kCanTransform);
                    QueryToWire(r.query, op);
                  } else if constexpr (std::is_same_v<R, core::TransformPointRequest>) {
                    QueryToWire(r.query, op);
                    if (const auto* p = std::get_if<Eigen::Vector3d>(&r.input)) {
                      op.kind = static_cast<std::uint32_t>(OpKind::kTransformPoint);
                      op.point = Vec(*p);
                    } else {
                      const auto& pose = std::get<core::PoseInput>(r.input);
                      op.kind = static_cast<std::uint32_t>(OpKind::kTransformPose);
                      op.pose.translation = Vec(pose.position);
                      op.pose.rotation = Quat(pose.orientation);
                    }
                  } else if constexpr (std::is_same_v<R, core::FramesRequest>) {
                    op.kind = static_cast<std::uint32_t>(OpKind::kFrames);
                  } else if constexpr (std::is_same_v<R, core::ConvertRequest>) {
                    op.kind = static_cast<std::uint32_t>(OpKind::kConvert);
                    op.from = RepToWire(r.from);
                    op.to_kind = static_cast<std::uint32_t>(r.to);
                    op.euler_sequence = Borrow(r.sequence);
                    op.degrees = r.degrees;
                  }
                },
                v);
          } else if constexpr (std::is_same_v<T, WaitOp>) {
            op.kind = static_cast<std::uint32_t>(OpKind::kWaitForTransform);
            QueryToWire(v.query, op);
            const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(v.timeout).count();
            op.timeout_ms = static_cast<std::uint32_t>(std::clamp<long long>(ms, 0, 0xFFFFFFFFll));
          } else if constexpr (std::is_same_v<T, GraphOp>) {
            op.kind = static_cast<std::uint32_t>(OpKind::kGraph);
          } else if constexpr (std::is_same_v<T, CreateStreamOp>) {
            op.kind = static_cast<std::uint32_t>(OpKind::kCreateStream);
            op.stream_name = Borrow(v.name);
            op.target = Borrow(v.target);
            op.source = Borrow(v.source);
            op.rate_hz = v.rate_hz;
          } else if constexpr (std::is_same_v<T, DeleteStreamOp>) {
            op.kind = static_cast<std::uint32_t>(OpKind::kDeleteStream);
            op.stream_name = Borrow(v.name);
          } else if constexpr (std::is_same_v<T, StatsOp>) {
            op.kind = static_cast<std::uint32_t>(OpKind::kStats);
          } else {
            op.kind = static_cast<std::uint32_t>(OpKind::kPing);
          }
        },
        sop);
    ops_.push_back(op);
  }
  request_.header = {client.hi, client.lo, seq};
  request_.ops._length = request_.ops._maximum = static_cast<std::uint32_t>(ops_.size());
  request_.ops._buffer = ops_.data();
  request_.ops._release = false;
}

WireReply::WireReply(const Guid128& client, std::uint64_t seq, std::span<const ServiceResult> results) {
  results_.reserve(results.size());
  for (const ServiceResult& res : results) {
    framegraph_wire_OpResult r = EmptyResult();
    const std::size_t index = res.reply.index();
    if (const auto* e = std::get_if<core::Error>(&res.reply)) {
      r.kind = res.kind == ResultKind::kCore ? 0 : static_cast<std::uint32_t>(res.kind);
      r.error = ErrorToWire(*e);
      results_.push_back(r);
      continue;
    }
    if (res.kind != ResultKind::kCore) {
      r.kind = static_cast<std::uint32_t>(res.kind);
      if (const auto* l = std::get_if<core::LookupReply>(&res.reply)) {
        r.stamp = ToWire(l->transform.stamp);
        r.transform = Xform(l->transform.X_target_source);
      }
      r.text = Borrow(res.text);
      if (res.kind == ResultKind::kStats) r.stats = ToWire(res.stats);
      results_.push_back(r);
      continue;
    }
    r.kind = static_cast<std::uint32_t>(index);
    std::visit(
        [&r, this](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, core::LookupReply>) {
            r.stamp = ToWire(v.transform.stamp);
            r.transform = Xform(v.transform.X_target_source);
          } else if constexpr (std::is_same_v<T, core::CanTransformReply>) {
            r.possible = v.possible();
            if (v.reason) r.error = ErrorToWire(*v.reason);
          } else if constexpr (std::is_same_v<T, core::TransformPointReply>) {
            r.stamp = ToWire(v.stamp);
            if (const auto* p = std::get_if<Eigen::Vector3d>(&v.output)) {
              r.point = Vec(*p);
            } else {
              const auto& pose = std::get<core::PoseOutput>(v.output);
              r.has_pose = true;
              r.pose.translation = Vec(pose.position);
              r.pose.rotation = Quat(pose.orientation);
            }
          } else if constexpr (std::is_same_v<T, core::FramesReply>) {
            auto& entries = frames_.emplace_back();
            entries.reserve(v.frames.size());
            for (const core::FrameInfo& f : v.frames) {
              entries.push_back({Borrow(f.name), Borrow(f.parent), f.is_static, ToWire(f.latest_stamp),
                                 ToWire(f.oldest_stamp), static_cast<std::uint32_t>(f.sample_count),
                                 Borrow(f.authority)});
            }
            r.frames._length = r.frames._maximum = static_cast<std::uint32_t>(entries.size());
            r.frames._buffer = entries.data();
            r.frames._release = false;
          } else if constexpr (std::is_same_v<T, core::ConvertReply>) {
            r.result = RepToWire(v.result);
            r.gimbal_lock = v.gimbal_lock;
          }
        },
        res.reply);
    results_.push_back(r);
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
