#include "framegraph/core/requests.h"

#include <array>
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <type_traits>
#include <utility>

#include "framegraph/core/checks.h"
#include "framegraph/core/format.h"
#include "framegraph/core/str_cat.h"
#include "segment_layout.h"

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
template <typename Graph>
Result<StampedTransform> LookupQuery(const Graph& graph, const TransformQuery& query) {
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

template <typename Graph>
Reply Run(const Graph& graph, const LookupRequest& request) {
  return LookupReplyFrom(LookupQuery(graph, request.query));
}

template <typename Graph>
Reply Run(const Graph& graph, const CanTransformRequest& request) {
  const TransformQuery& query = request.query;
  if (Status s = CheckQuery(query); !s) return CanTransformReply{std::move(s).error()};
  Status status = query.time_travel
                      ? graph.CanTransform(query.target, QueryTime::FromEdge(query.time), query.source,
                                           QueryTime::FromEdge(query.time_travel->source_time), query.time_travel->fixed)
                      : graph.CanTransform(query.target, query.source, QueryTime::FromEdge(query.time));
  if (!status) return CanTransformReply{std::move(status).error()};
  return CanTransformReply{};
}

template <typename Graph>
Reply Run(const Graph& graph, const TransformPointRequest& request) {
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

template <typename Graph>
Reply Run(const Graph& graph, const FramesRequest&) {
  return FramesReply{graph.Frames()};
}

// The output half of convert, shared by every op that answers with rotations: `sequence` is
// required for and only for euler.
Status CheckOutput(const RepOutput& output) {
  if (output.to != RotationKind::kEuler && !output.sequence.empty()) {
    return InvalidArgument("sequence applies only to conversions to euler, not to " +
                           std::string(ToString(output.to)));
  }
  if (output.to == RotationKind::kEuler && output.sequence.empty()) {
    return InvalidArgument("a conversion to euler needs a sequence, e.g. \"ZYX\"");
  }
  return Ok{};
}

Result<ConvertReply> Express(const Rotation& R, const RepOutput& output) {
  ConvertReply reply;
  Result<RotationRep> out = FromRotation(R, output.to, output.sequence, output.degrees, &reply.gimbal_lock);
  if (!out) return std::move(out).error();
  reply.result = std::move(*out);
  return reply;
}

// The input half of convert: every number finite, then a rotation, errors prefixed with the REP's
// path (`from.quaternion: ...`, `rotations[2].matrix: ...`).
Result<Rotation> ReadRep(const RotationRep& rep, std::string_view field) {
  if (Status s = CheckFinite(rep, field); !s) return std::move(s).error();
  Result<Rotation> R = ToRotation(rep);
  if (!R) {
    Error error = std::move(R).error();
    error.message = StrCat(field, ".", ToString(KindOf(rep)), ": ", error.message);
    return error;
  }
  return R;
}

Reply Run(const ConvertRequest& request) {
  const RepOutput output{request.to, request.sequence, request.degrees};
  if (Status s = CheckOutput(output); !s) return std::move(s).error();
  Result<Rotation> R = ReadRep(request.from, "from");
  if (!R) return std::move(R).error();
  Result<ConvertReply> reply = Express(*R, output);
  if (!reply) return std::move(reply).error();
  return std::move(*reply);
}

// ---- algebra ----

// A list of an algebra request: not empty, and within kMaxAlgebraItems.
Status CheckListSize(std::size_t size, std::string_view field) {
  if (size == 0) return InvalidArgument(StrCat("field \"", field, "\" must not be empty"));
  if (size > kMaxAlgebraItems) {
    return InvalidArgument(StrCat("field \"", field, "\" holds ", std::to_string(size), " items, more than the limit of ",
                                  std::to_string(kMaxAlgebraItems)));
  }
  return Ok{};
}

Result<std::vector<Rotation>> ReadReps(const std::vector<RotationRep>& reps, std::string_view field) {
  if (Status s = CheckListSize(reps.size(), field); !s) return std::move(s).error();
  std::vector<Rotation> out;
  out.reserve(reps.size());
  for (std::size_t i = 0; i < reps.size(); ++i) {
    Result<Rotation> R = ReadRep(reps[i], StrCat(field, Index(i)));
    if (!R) return std::move(R).error();
    out.push_back(*R);
  }
  return out;
}

Result<RigidTransform> ReadPose(const PoseRep& pose, std::string_view field) {
  if (Status s = CheckFinite3(pose.translation, StrCat(field, ".translation")); !s) return std::move(s).error();
  Result<Rotation> R = ReadRep(pose.rotation, StrCat(field, ".rotation"));
  if (!R) return std::move(R).error();
  return RigidTransform(*R, pose.translation);
}

// Fractions of slerp and interpolate: finite and in [0, 1] (no extrapolation: the contract is
// interpolation between the two given ends).
Status CheckFractions(const std::vector<double>& t) {
  if (Status s = CheckListSize(t.size(), "t"); !s) return s;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::string field = StrCat("t", Index(i));
    if (Status s = CheckFinite(t[i], field); !s) return s;
    if (!(t[i] >= 0 && t[i] <= 1)) {
      return InvalidArgument(StrCat("field \"", field, "\" must be in [0, 1], got ", FormatNumber(t[i])));
    }
  }
  return Ok{};
}

Result<PoseResult> ExpressPose(const RigidTransform& X, const RepOutput& output) {
  if (!AllFinite(X.translation())) return Overflow("the resulting translation");
  Result<ConvertReply> R = Express(X.rotation(), output);
  if (!R) return std::move(R).error();
  return PoseResult{X.translation(), std::move(*R)};
}

Reply Run(const ComposeRequest& request) {
  if (Status s = CheckOutput(request.output); !s) return std::move(s).error();
  Result<std::vector<Rotation>> rotations = ReadReps(request.rotations, "rotations");
  if (!rotations) return std::move(rotations).error();
  Rotation R;
  for (const Rotation& R_i : *rotations) R = R * R_i;
  // Renormalised once here (operator* does not, for the lookup hot path): a chain of 4096
  // products must still give a unit quaternion.
  Result<Rotation> unit = Rotation::FromQuaternion(R.quaternion());
  if (!unit) return std::move(unit).error();
  Result<ConvertReply> reply = Express(*unit, request.output);
  if (!reply) return std::move(reply).error();
  return std::move(*reply);
}

Reply Run(const InverseRequest& request) {
  if (Status s = CheckOutput(request.output); !s) return std::move(s).error();
  Result<Rotation> R = ReadRep(request.rotation, "rotation");
  if (!R) return std::move(R).error();
  Result<ConvertReply> reply = Express(R->inverse(), request.output);
  if (!reply) return std::move(reply).error();
  return std::move(*reply);
}

Reply Run(const ApplyRequest& request) {
  Result<Rotation> R = ReadRep(request.rotation, "rotation");
  if (!R) return std::move(R).error();
  if (Status s = CheckListSize(request.vectors.size(), "vectors"); !s) return std::move(s).error();
  VectorsReply reply;
  reply.vectors.reserve(request.vectors.size());
  for (std::size_t i = 0; i < request.vectors.size(); ++i) {
    const std::string field = StrCat("vectors", Index(i));
    const Eigen::Vector3d& v = request.vectors[i];
    if (Status s = CheckFiniteArray3({v.x(), v.y(), v.z()}, field); !s) return std::move(s).error();
    const Eigen::Vector3d out = *R * v;
    if (!AllFinite(out)) return Overflow(StrCat("the rotated ", field));
    reply.vectors.push_back(out);
  }
  return reply;
}

Reply Run(const SlerpRequest& request) {
  if (Status s = CheckOutput(request.output); !s) return std::move(s).error();
  Result<Rotation> a = ReadRep(request.a, "a");
  if (!a) return std::move(a).error();
  Result<Rotation> b = ReadRep(request.b, "b");
  if (!b) return std::move(b).error();
  if (Status s = CheckFractions(request.t); !s) return std::move(s).error();
  RotationListReply reply;
  reply.results.reserve(request.t.size());
  for (double t : request.t) {
    Result<ConvertReply> R = Express(Rotation::Slerp(*a, *b, t), request.output);
    if (!R) return std::move(R).error();
    reply.results.push_back(std::move(*R));
  }
  return reply;
}

Reply Run(const AngleRequest& request) {
  Result<Rotation> a = ReadRep(request.a, "a");
  if (!a) return std::move(a).error();
  Result<Rotation> b = ReadRep(request.b, "b");
  if (!b) return std::move(b).error();
  return AngleReply{a->AngleTo(*b)};
}

Reply Run(const MeanRequest& request) {
  if (Status s = CheckOutput(request.output); !s) return std::move(s).error();
  Result<std::vector<Rotation>> rotations = ReadReps(request.rotations, "rotations");
  if (!rotations) return std::move(rotations).error();
  // Weights are optional (all 1); given, they are as many as the rotations (WeightedMean checks
  // that and each weight's value, naming it).
  std::span<const double> weights;
  if (request.weights) {
    if (Status s = CheckListSize(request.weights->size(), "weights"); !s) return std::move(s).error();
    weights = *request.weights;
  }
  Result<Rotation> mean = WeightedMean(*rotations, weights);
  if (!mean) return std::move(mean).error();
  Result<ConvertReply> reply = Express(*mean, request.output);
  if (!reply) return std::move(reply).error();
  return std::move(*reply);
}

Reply Run(const ComposePosesRequest& request) {
  if (Status s = CheckOutput(request.output); !s) return std::move(s).error();
  if (Status s = CheckListSize(request.poses.size(), "poses"); !s) return std::move(s).error();
  RigidTransform X;
  for (std::size_t i = 0; i < request.poses.size(); ++i) {
    Result<RigidTransform> X_i = ReadPose(request.poses[i], StrCat("poses", Index(i)));
    if (!X_i) return std::move(X_i).error();
    X = X * *X_i;
  }
  Result<Rotation> unit = Rotation::FromQuaternion(X.rotation().quaternion());
  if (!unit) return std::move(unit).error();
  Result<PoseResult> pose = ExpressPose(RigidTransform(*unit, X.translation()), request.output);
  if (!pose) return std::move(pose).error();
  return PoseReply{std::move(*pose)};
}

Reply Run(const InversePoseRequest& request) {
  if (Status s = CheckOutput(request.output); !s) return std::move(s).error();
  Result<RigidTransform> X = ReadPose(request.pose, "pose");
  if (!X) return std::move(X).error();
  Result<PoseResult> pose = ExpressPose(X->inverse(), request.output);
  if (!pose) return std::move(pose).error();
  return PoseReply{std::move(*pose)};
}

Reply Run(const InterpolateRequest& request) {
  if (Status s = CheckOutput(request.output); !s) return std::move(s).error();
  Result<RigidTransform> a = ReadPose(request.a, "a");
  if (!a) return std::move(a).error();
  Result<RigidTransform> b = ReadPose(request.b, "b");
  if (!b) return std::move(b).error();
  if (Status s = CheckFractions(request.t); !s) return std::move(s).error();
  PoseListReply reply;
  reply.poses.reserve(request.t.size());
  for (double t : request.t) {
    Result<PoseResult> pose = ExpressPose(RigidTransform::Interpolate(*a, *b, t), request.output);
    if (!pose) return std::move(pose).error();
    reply.poses.push_back(std::move(*pose));
  }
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
    std::string_view operator()(const ComposeRequest&) const { return "compose"; }
    std::string_view operator()(const InverseRequest&) const { return "inverse"; }
    std::string_view operator()(const ApplyRequest&) const { return "apply"; }
    std::string_view operator()(const SlerpRequest&) const { return "slerp"; }
    std::string_view operator()(const AngleRequest&) const { return "angle"; }
    std::string_view operator()(const MeanRequest&) const { return "mean"; }
    std::string_view operator()(const ComposePosesRequest&) const { return "compose"; }
    std::string_view operator()(const InversePoseRequest&) const { return "inverse"; }
    std::string_view operator()(const InterpolateRequest&) const { return "interpolate"; }
  };
  return std::visit(Namer{}, request);
}

namespace {

/// Answers every request but a set against `graph`: the one dispatch both Execute and
/// internal::ExecuteRead use. A set goes to `set`.
template <typename Graph, typename SetFn>
Reply Dispatch(const Graph& graph, const Request& request, SetFn&& set) {
  struct Executor {
    const Graph& graph;
    SetFn& set;
    Reply operator()(const SetRequest& r) const { return set(r); }
    Reply operator()(const LookupRequest& r) const { return Run(graph, r); }
    Reply operator()(const CanTransformRequest& r) const { return Run(graph, r); }
    Reply operator()(const TransformPointRequest& r) const { return Run(graph, r); }
    Reply operator()(const FramesRequest& r) const { return Run(graph, r); }
    // The algebra needs no graph: each op is answered from its own values.
    Reply operator()(const ConvertRequest& r) const { return Run(r); }
    Reply operator()(const ComposeRequest& r) const { return Run(r); }
    Reply operator()(const InverseRequest& r) const { return Run(r); }
    Reply operator()(const ApplyRequest& r) const { return Run(r); }
    Reply operator()(const SlerpRequest& r) const { return Run(r); }
    Reply operator()(const AngleRequest& r) const { return Run(r); }
    Reply operator()(const MeanRequest& r) const { return Run(r); }
    Reply operator()(const ComposePosesRequest& r) const { return Run(r); }
    Reply operator()(const InversePoseRequest& r) const { return Run(r); }
    Reply operator()(const InterpolateRequest& r) const { return Run(r); }
  };
  return std::visit(Executor{graph, set}, request);
}

}  // namespace

Status CheckLookupQuery(const TransformQuery& query) { return CheckQuery(query); }

Reply LookupReplyFrom(Result<StampedTransform> X_TS) {
  if (!X_TS) return std::move(X_TS).error();
  if (!AllFinite(X_TS->X_target_source.translation())) return Overflow("the composed translation");
  return LookupReply{*X_TS};
}

Reply Execute(FrameGraph& graph, const Request& request) {
  return Dispatch(std::as_const(graph), request, [&graph](const SetRequest& r) { return Run(graph, r); });
}

bool IsReadOnly(const Request& request) { return !std::holds_alternative<SetRequest>(request); }

namespace internal {

template <typename Graph>
Reply ExecuteRead(const Graph& graph, const Request& request) {
  return Dispatch(graph, request, [](const SetRequest&) -> Reply {
    return InvalidArgument("a set needs the service: it cannot be answered from a read-only graph");
  });
}

template Reply ExecuteRead<SegmentGraph>(const SegmentGraph& graph, const Request& request);
template Reply ExecuteRead<FrameGraph>(const FrameGraph& graph, const Request& request);

}  // namespace internal

}  // namespace framegraph::core
