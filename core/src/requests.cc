#include "framegraph/core/requests.h"

#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <type_traits>
#include <utility>

#include "framegraph/core/checks.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::core {
namespace {

// Frames: T target, S source, F fixed, Q the point or pose being transformed.

constexpr double kPi = std::numbers::pi;

// Divide by 180 (or π) first: 90° → 0.5·π and π/2 → 0.5·180 are then exact.
double DegreesToRadians(double degrees) { return degrees / 180.0 * kPi; }
double RadiansToDegrees(double radians) { return radians / kPi * 180.0; }
double ToRadians(double angle, bool degrees) { return degrees ? DegreesToRadians(angle) : angle; }
double FromRadians(double angle_rad, bool degrees) { return degrees ? RadiansToDegrees(angle_rad) : angle_rad; }

// Every time of a request: not before the epoch (ROS stamps count seconds since 1970, and the
// edges spell "latest" as 0, so a negative time is a mistake), and within what the DDS wire
// carries, so `batch --local` refuses what the service would never receive intact.
Status CheckTime(TimePoint t, std::string_view field) {
  if (t < kTimeZero) {
    return InvalidArgument(StrCat("field \"", field, "\" must not be negative, got ", FormatSeconds(t), " s"));
  }
  return ValidateWireTime(t, field);
}

using core::CheckFinite;  // the double overload, beside the ones below

// The numbers of a request, each by its contract path (docs/batch.md), so that NaN from the DDS
// wire is refused with the text a JSON line would get.
Status CheckFinite3(const Eigen::Vector3d& v, std::string_view field) {
  static constexpr std::string_view kAxes[] = {".x", ".y", ".z"};
  for (Eigen::Index i = 0; i < 3; ++i) {
    if (Status s = CheckFinite(v(i), StrCat(field, kAxes[i])); !s) return s;
  }
  return Ok{};
}

Status CheckFinite(const QuaternionWxyz& q, std::string_view field) {
  if (Status s = CheckFinite(q.w, StrCat(field, ".w")); !s) return s;
  if (Status s = CheckFinite(q.x, StrCat(field, ".x")); !s) return s;
  if (Status s = CheckFinite(q.y, StrCat(field, ".y")); !s) return s;
  return CheckFinite(q.z, StrCat(field, ".z"));
}

// "[0]", "[1]", "[2]".
std::string Index(std::size_t i) { return StrCat("[", std::to_string(i), "]"); }

Status CheckFiniteArray3(const std::array<double, 3>& a, std::string_view field) {
  for (std::size_t i = 0; i < 3; ++i) {
    if (Status s = CheckFinite(a[i], StrCat(field, Index(i))); !s) return s;
  }
  return Ok{};
}

Status CheckFinite(const RotationRep& rep, std::string_view field) {
  const std::string path = StrCat(field, ".", ToString(KindOf(rep)));
  return std::visit(
      [&](const auto& r) -> Status {
        using T = std::decay_t<decltype(r)>;
        if constexpr (std::is_same_v<T, QuaternionRep>) {
          return CheckFinite(r.q, path);
        } else if constexpr (std::is_same_v<T, MatrixRep>) {
          for (std::size_t i = 0; i < 3; ++i) {
            if (Status s = CheckFiniteArray3(r.rows[i], StrCat(path, Index(i))); !s) return s;
          }
          return Ok{};
        } else if constexpr (std::is_same_v<T, EulerRep>) {
          return CheckFiniteArray3(r.angles, StrCat(path, ".angles"));
        } else if constexpr (std::is_same_v<T, RpyRep>) {
          if (Status s = CheckFinite(r.roll, StrCat(path, ".roll")); !s) return s;
          if (Status s = CheckFinite(r.pitch, StrCat(path, ".pitch")); !s) return s;
          return CheckFinite(r.yaw, StrCat(path, ".yaw"));
        } else if constexpr (std::is_same_v<T, AxisAngleRep>) {
          const std::array<double, 3> axis{r.axis.x(), r.axis.y(), r.axis.z()};
          if (Status s = CheckFiniteArray3(axis, StrCat(path, ".axis")); !s) return s;
          return CheckFinite(r.angle, StrCat(path, ".angle"));
        } else {
          static_assert(std::is_same_v<T, RotationVectorRep>);
          const Eigen::Vector3d& v = r.rotation_vector;
          return CheckFiniteArray3({v.x(), v.y(), v.z()}, path);
        }
      },
      rep);
}

Status CheckQuery(const TransformQuery& query) {
  if (Status s = CheckTime(query.time, query.time_travel ? "target_time" : "time"); !s) return s;
  if (query.time_travel) {
    if (Status s = CheckTime(query.time_travel->source_time, "source_time"); !s) return s;
  }
  return Ok{};
}

// The edges' 0 ("latest") becomes QueryTime::Latest() here, the one place Execute reads it.
Result<StampedTransform> LookupQuery(const FrameGraph& graph, const TransformQuery& query) {
  if (Status s = CheckQuery(query); !s) return std::move(s).error();
  if (query.time_travel) {
    return graph.Lookup(query.target, QueryTime::FromEdge(query.time), query.source,
                        QueryTime::FromEdge(query.time_travel->source_time), query.time_travel->fixed);
  }
  return graph.Lookup(query.target, query.source, QueryTime::FromEdge(query.time));
}

bool AllFinite(const Eigen::Vector3d& v) { return v.allFinite(); }

Error Overflow(std::string_view what) {
  return InvalidArgument(std::string(what) + " is not finite (the numbers overflowed)");
}

Reply Run(FrameGraph& graph, const SetRequest& request) {
  if (Status s = CheckTime(request.stamp, "stamp"); !s) return std::move(s).error();
  if (Status s = CheckFinite3(request.p_PoCo_P, "translation"); !s) return std::move(s).error();
  if (Status s = CheckFinite(request.q_PC, "rotation"); !s) return std::move(s).error();
  const QuaternionWxyz& q = request.q_PC;
  Result<Rotation> R_PC = Rotation::FromQuaternion(q.w, q.x, q.y, q.z);
  if (!R_PC) {
    Error error = std::move(R_PC).error();
    error.message = "rotation: " + error.message;
    return error;
  }
  Result<RigidTransform> X_PC = RigidTransform::Make(*R_PC, request.p_PoCo_P);
  if (!X_PC) {
    Error error = std::move(X_PC).error();
    error.message = "translation: " + error.message;
    return error;
  }
  Status status = graph.Set(request.parent, request.child, request.stamp, *X_PC, request.is_static, request.authority);
  if (!status) return std::move(status).error();
  return SetReply{};
}

Reply Run(const FrameGraph& graph, const LookupRequest& request) {
  Result<StampedTransform> X_TS = LookupQuery(graph, request.query);
  if (!X_TS) return std::move(X_TS).error();
  if (!AllFinite(X_TS->X_target_source.translation())) return Overflow("the composed translation");
  return LookupReply{*X_TS};
}

Reply Run(const FrameGraph& graph, const CanTransformRequest& request) {
  const TransformQuery& query = request.query;
  if (Status s = CheckQuery(query); !s) return CanTransformReply{std::move(s).error()};
  Status status = query.time_travel
                      ? graph.CanTransform(query.target, QueryTime::FromEdge(query.time), query.source,
                                           QueryTime::FromEdge(query.time_travel->source_time), query.time_travel->fixed)
                      : graph.CanTransform(query.target, query.source, QueryTime::FromEdge(query.time));
  if (!status) return CanTransformReply{std::move(status).error()};
  return CanTransformReply{};
}

Reply Run(const FrameGraph& graph, const TransformPointRequest& request) {
  // Validate the input before the lookup, so a malformed pose is reported as such even when the
  // frames are unknown.
  std::optional<Rotation> R_SQ;
  if (const auto* pose = std::get_if<PoseInput>(&request.input)) {
    if (Status s = CheckFinite3(pose->position, "pose.position"); !s) return std::move(s).error();
    if (Status s = CheckFinite(pose->orientation, "pose.orientation"); !s) return std::move(s).error();
    const QuaternionWxyz& q = pose->orientation;
    Result<Rotation> r = Rotation::FromQuaternion(q.w, q.x, q.y, q.z);
    if (!r) {
      Error error = std::move(r).error();
      error.message = "pose.orientation: " + error.message;
      return error;
    }
    R_SQ = *r;
  } else if (Status s = CheckFinite3(std::get<Eigen::Vector3d>(request.input), "point"); !s) {
    return std::move(s).error();
  }

  Result<StampedTransform> X_TS = LookupQuery(graph, request.query);
  if (!X_TS) return std::move(X_TS).error();
  const RigidTransform& X = X_TS->X_target_source;

  TransformPointReply reply;
  reply.stamp = X_TS->stamp;
  if (const auto* pose = std::get_if<PoseInput>(&request.input)) {
    const RigidTransform X_SQ(*R_SQ, pose->position);
    const RigidTransform X_TQ = X * X_SQ;
    if (!AllFinite(X_TQ.translation())) return Overflow("the transformed position");
    reply.output = PoseOutput{X_TQ.translation(), X_TQ.rotation()};
  } else {
    const Eigen::Vector3d p_TQ = X * std::get<Eigen::Vector3d>(request.input);
    if (!AllFinite(p_TQ)) return Overflow("the transformed point");
    reply.output = p_TQ;
  }
  return reply;
}

Reply Run(const FrameGraph& graph, const FramesRequest&) { return FramesReply{graph.Frames()}; }

Reply Run(const ConvertRequest& request) {
  if (request.to != RotationKind::kEuler && !request.sequence.empty()) {
    return InvalidArgument("sequence applies only to conversions to euler, not to " +
                           std::string(ToString(request.to)));
  }
  if (request.to == RotationKind::kEuler && request.sequence.empty()) {
    return InvalidArgument("a conversion to euler needs a sequence, e.g. \"ZYX\"");
  }
  if (Status s = CheckFinite(request.from, "from"); !s) return std::move(s).error();
  Result<Rotation> R = ToRotation(request.from);
  if (!R) {
    Error error = std::move(R).error();
    error.message = "from." + std::string(ToString(KindOf(request.from))) + ": " + error.message;
    return error;
  }
  ConvertReply reply;
  Result<RotationRep> out = FromRotation(*R, request.to, request.sequence, request.degrees, &reply.gimbal_lock);
  if (!out) return std::move(out).error();
  reply.result = std::move(*out);
  return reply;
}

}  // namespace

std::string_view ToString(RotationKind kind) {
  switch (kind) {
    case RotationKind::kQuaternion: return "quaternion";
    case RotationKind::kMatrix: return "matrix";
    case RotationKind::kEuler: return "euler";
    case RotationKind::kRpy: return "rpy";
    case RotationKind::kAxisAngle: return "axis_angle";
    case RotationKind::kRotationVector: return "rotation_vector";
  }
  return "";
}

std::optional<RotationKind> ParseRotationKind(std::string_view name) {
  for (RotationKind kind : {RotationKind::kQuaternion, RotationKind::kMatrix, RotationKind::kEuler, RotationKind::kRpy,
                            RotationKind::kAxisAngle, RotationKind::kRotationVector}) {
    if (ToString(kind) == name) return kind;
  }
  return std::nullopt;
}

RotationKind KindOf(const RotationRep& rep) {
  static_assert(std::variant_size_v<RotationRep> == 6);
  return static_cast<RotationKind>(rep.index());
}

Result<Rotation> ToRotation(const RotationRep& rep) {
  return std::visit(
      [](const auto& r) -> Result<Rotation> {
        using T = std::decay_t<decltype(r)>;
        if constexpr (std::is_same_v<T, QuaternionRep>) {
          return Rotation::FromQuaternion(r.q.w, r.q.x, r.q.y, r.q.z);
        } else if constexpr (std::is_same_v<T, MatrixRep>) {
          Eigen::Matrix3d R;
          for (Eigen::Index i = 0; i < 3; ++i) {
            for (Eigen::Index j = 0; j < 3; ++j) {
              R(i, j) = r.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
            }
          }
          return Rotation::FromMatrix(R);
        } else if constexpr (std::is_same_v<T, EulerRep>) {
          const Eigen::Vector3d angles_rad(ToRadians(r.angles[0], r.degrees), ToRadians(r.angles[1], r.degrees),
                                           ToRadians(r.angles[2], r.degrees));
          return Rotation::FromEuler(std::string_view(r.sequence), angles_rad);
        } else if constexpr (std::is_same_v<T, RpyRep>) {
          return Rotation::FromRollPitchYaw(ToRadians(r.roll, r.degrees), ToRadians(r.pitch, r.degrees),
                                            ToRadians(r.yaw, r.degrees));
        } else if constexpr (std::is_same_v<T, AxisAngleRep>) {
          return Rotation::FromAxisAngle(r.axis, ToRadians(r.angle, r.degrees));
        } else {
          static_assert(std::is_same_v<T, RotationVectorRep>);
          return Rotation::FromRotationVector(r.rotation_vector);
        }
      },
      rep);
}

Result<RotationRep> FromRotation(const Rotation& R, RotationKind kind, std::string_view sequence, bool degrees,
                                 bool* gimbal_lock) {
  if (gimbal_lock != nullptr) *gimbal_lock = false;
  switch (kind) {
    case RotationKind::kQuaternion: {
      const Eigen::Quaterniond& q = R.quaternion();
      return RotationRep(QuaternionRep{QuaternionWxyz{q.w(), q.x(), q.y(), q.z()}});
    }
    case RotationKind::kMatrix: {
      const Eigen::Matrix3d m = R.ToMatrix();
      MatrixRep rep;
      for (Eigen::Index i = 0; i < 3; ++i) {
        for (Eigen::Index j = 0; j < 3; ++j) rep.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = m(i, j);
      }
      return RotationRep(rep);
    }
    case RotationKind::kEuler: {
      Result<EulerSequence> parsed = EulerSequence::Parse(sequence);
      if (!parsed) return std::move(parsed).error();
      const EulerAngles e = R.ToEuler(*parsed);
      if (gimbal_lock != nullptr) *gimbal_lock = e.gimbal_lock;
      EulerRep rep;
      rep.sequence = parsed->name();
      for (Eigen::Index i = 0; i < 3; ++i) {
        rep.angles[static_cast<std::size_t>(i)] = FromRadians(e.angles_rad(i), degrees);
      }
      rep.degrees = degrees;
      return RotationRep(rep);
    }
    case RotationKind::kRpy: {
      const RollPitchYaw rpy = R.ToRollPitchYaw();
      if (gimbal_lock != nullptr) *gimbal_lock = rpy.gimbal_lock;
      return RotationRep(RpyRep{FromRadians(rpy.roll_rad, degrees), FromRadians(rpy.pitch_rad, degrees),
                                FromRadians(rpy.yaw_rad, degrees), degrees});
    }
    case RotationKind::kAxisAngle: {
      const AxisAngle aa = R.ToAxisAngle();
      return RotationRep(AxisAngleRep{aa.axis, FromRadians(aa.angle_rad, degrees), degrees});
    }
    case RotationKind::kRotationVector:
      return RotationRep(RotationVectorRep{R.ToRotationVector()});
  }
  return InvalidArgument("unknown rotation kind " + std::to_string(static_cast<int>(kind)));
}

std::string_view OpName(const Request& request) {
  struct Namer {
    std::string_view operator()(const SetRequest&) const { return "set"; }
    std::string_view operator()(const LookupRequest&) const { return "lookup"; }
    std::string_view operator()(const CanTransformRequest&) const { return "can_transform"; }
    std::string_view operator()(const TransformPointRequest& r) const {
      return std::holds_alternative<PoseInput>(r.input) ? "transform_pose" : "transform_point";
    }
    std::string_view operator()(const FramesRequest&) const { return "frames"; }
    std::string_view operator()(const ConvertRequest&) const { return "convert"; }
  };
  return std::visit(Namer{}, request);
}

Reply Execute(FrameGraph& graph, const Request& request) {
  struct Executor {
    FrameGraph& graph;
    Reply operator()(const SetRequest& r) const { return Run(graph, r); }
    Reply operator()(const LookupRequest& r) const { return Run(std::as_const(graph), r); }
    Reply operator()(const CanTransformRequest& r) const { return Run(std::as_const(graph), r); }
    Reply operator()(const TransformPointRequest& r) const { return Run(std::as_const(graph), r); }
    Reply operator()(const FramesRequest& r) const { return Run(std::as_const(graph), r); }
    Reply operator()(const ConvertRequest& r) const { return Run(r); }
  };
  return std::visit(Executor{graph}, request);
}

}  // namespace framegraph::core
