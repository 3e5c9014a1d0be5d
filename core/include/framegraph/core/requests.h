#pragma once

// The typed request/reply model of framegraph: what a client can ask of a frame graph, and what it
// gets back, independent of any transport. The JSON-lines codec (framegraph::json) and the DDS
// service both map their wire forms onto these types and call Execute(), which is the single place
// that gives a request its meaning. Because both paths run the same Execute() and the same
// formatter, `framegraph batch` over DDS answers exactly as `framegraph batch --local` does.
//
// Edge vocabulary (tf2): lookup(target = A, source = B) returns X_AB, the pose of B in A, which maps
// points measured in B into A. This model is the contract's, so its times keep the edge convention:
// kTimeZero means "latest" wherever a field says so (tf2's TimePointZero). Execute() turns that
// into QueryTime::Latest() for the graph (QueryTime::FromEdge), the one place it is read.
//
// The request types hold *raw* values as they arrived (e.g. a quaternion's four numbers, an Euler
// sequence as text): validation happens in Execute(), so every transport gets the same errors with
// the same texts.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/result.h"
#include "framegraph/core/rigid_transform.h"
#include "framegraph/core/rotation.h"
#include "framegraph/core/time.h"

namespace framegraph::core {

// ---------------------------------------------------------------------------------------------
// Plain value pieces.

/// Four quaternion components as received, named (never a bare array: orders differ between
/// libraries). Not necessarily unit: Execute() normalises any quaternion with norm >= 1e-12 and
/// rejects smaller ones, as ROS 2 tf2 does.
struct QuaternionWxyz {
  double w = 1;
  double x = 0;
  double y = 0;
  double z = 0;
  friend bool operator==(const QuaternionWxyz&, const QuaternionWxyz&) = default;
};

/// A pose as received: position (meters) and orientation (raw quaternion).
/// In TransformPointRequest it is X_SQ: pose of some frame Q expressed in the source frame S.
struct PoseInput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  QuaternionWxyz orientation;
};

// ---------------------------------------------------------------------------------------------
// Rotation representations (for convert). Angles are radians unless `degrees` is true.

struct QuaternionRep {
  QuaternionWxyz q;
};
/// Row-major 3×3: rows[i][j] = R(i, j). Columns are the rotated frame's axes expressed in the
/// reference frame (docs/conventions.md, "Rotation matrices").
struct MatrixRep {
  std::array<std::array<double, 3>, 3> rows{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
};
/// Euler angles in scipy's notation ("ZYX" intrinsic, "xyz" extrinsic); angle i belongs to letter
/// i. The sequence is text so that Execute() reports a bad one as kInvalidArgument.
struct EulerRep {
  std::string sequence;
  std::array<double, 3> angles{};
  bool degrees = false;
};
/// R = Rz(yaw)·Ry(pitch)·Rx(roll) (extrinsic x-y-z = intrinsic Z-Y'-X'').
struct RpyRep {
  double roll = 0;
  double pitch = 0;
  double yaw = 0;
  bool degrees = false;
};
/// Axis (any non-zero length on input; unit on output) and angle.
struct AxisAngleRep {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double angle = 0;
  bool degrees = false;
};
/// θ·u, always radians.
struct RotationVectorRep {
  Eigen::Vector3d rotation_vector = Eigen::Vector3d::Zero();
};

using RotationRep = std::variant<QuaternionRep, MatrixRep, EulerRep, RpyRep, AxisAngleRep, RotationVectorRep>;

/// The target of a conversion, one per RotationRep alternative (same order).
enum class RotationKind { kQuaternion, kMatrix, kEuler, kRpy, kAxisAngle, kRotationVector };

/// Contract spellings: "quaternion", "matrix", "euler", "rpy", "axis_angle", "rotation_vector".
std::string_view ToString(RotationKind kind);
std::optional<RotationKind> ParseRotationKind(std::string_view name);
/// The kind of a representation (its variant index).
RotationKind KindOf(const RotationRep& rep);

/// Validates a representation and builds the rotation: R_AB from whatever the rep describes.
/// Errors (kInvalidArgument) are Rotation's: non-finite numbers, zero quaternion or axis,
/// non-orthonormal or reflecting matrix, unknown Euler sequence.
Result<Rotation> ToRotation(const RotationRep& rep);

/// Expresses `R` as `kind`. `sequence` is used for kEuler only (error if it does not parse);
/// `degrees` sets the angle unit of kEuler, kRpy and kAxisAngle outputs (the others have none).
/// `gimbal_lock`, if given, is set when an Euler/RPY output met gimbal lock (third angle set to 0).
Result<RotationRep> FromRotation(const Rotation& R, RotationKind kind, std::string_view sequence, bool degrees,
                                 bool* gimbal_lock = nullptr);

// ---------------------------------------------------------------------------------------------
// Requests.

/// Insert X_PC, child C's pose in parent P (tf2 setTransform).
struct SetRequest {
  std::string parent;
  std::string child;
  TimePoint stamp = kTimeZero;
  bool is_static = false;
  Eigen::Vector3d p_PoCo_P = Eigen::Vector3d::Zero();  ///< translation, meters
  QuaternionWxyz q_PC;                                 ///< rotation, normalised by Execute()
  std::string authority;                               ///< who sets it (e.g. a DDS writer GUID); may be ""
};

/// The time-travel part of a query (tf2's advanced lookupTransform): the source is taken at
/// `source_time`, the target at the query's `time`, through `fixed`, assumed not to move.
struct TimeTravel {
  TimePoint source_time = kTimeZero;  ///< kTimeZero: latest
  std::string fixed;
};

/// Which transform a lookup-like request is about: X_target_source.
struct TransformQuery {
  std::string target;
  std::string source;
  /// When to look. kTimeZero: latest common time. With time_travel, this is the *target* time.
  TimePoint time = kTimeZero;
  std::optional<TimeTravel> time_travel;
};

/// Returns X_target_source (tf2 lookupTransform, simple or advanced form).
struct LookupRequest {
  TransformQuery query;
};

/// Whether the lookup would succeed, and if not why (tf2 canTransform). Never fails itself for a
/// graph reason: every graph error becomes a "not possible" reply carrying that error.
struct CanTransformRequest {
  TransformQuery query;
};

/// Maps a point p_SQ (or a pose X_SQ) from the source frame S into the target frame T:
/// p_TQ = X_TS * p_SQ; X_TQ = X_TS * X_SQ (tf2::doTransform for Point and Pose).
struct TransformPointRequest {
  TransformQuery query;
  std::variant<Eigen::Vector3d, PoseInput> input = Eigen::Vector3d::Zero();  ///< a point (meters) or a pose
};

/// Lists every frame (FrameGraph::Frames()).
struct FramesRequest {};

/// Converts a rotation between representations.
struct ConvertRequest {
  RotationRep from;
  RotationKind to = RotationKind::kQuaternion;
  std::string sequence;  ///< for to == kEuler: e.g. "ZYX"; must be empty otherwise
  bool degrees = false;  ///< output angle unit for kEuler, kRpy, kAxisAngle
};

// ---------------------------------------------------------------------------------------------
// Rotation and pose algebra (docs/batch.md, "Algebra"). Answered from the request alone: the
// graph is not read. Inputs are RotationReps, validated exactly as convert's `from`; every result
// rotation is written as convert writes its `result` (RepOutput, FromRotation).

/// The most items any list of an algebra request may hold (rotations, poses, vectors, t, weights).
/// A bound of the contract, so `batch --local` refuses what the service refuses; 4096 matrices
/// make a request of about 300 KB, well inside the service's request and reply limits.
inline constexpr std::size_t kMaxAlgebraItems = 4096;

/// How a result rotation is written: convert's `to`, `sequence`, `degrees` (same rules: sequence
/// required for and only for kEuler).
struct RepOutput {
  RotationKind to = RotationKind::kQuaternion;
  std::string sequence;
  bool degrees = false;
};

/// A pose X_AB as the algebra takes it: translation p_AoBo_A (meters) and rotation R_AB.
struct PoseRep {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  RotationRep rotation;
};

/// R = R_1 · R_2 · … · R_n (R_AB · R_BC · … : inner letters cancel).
struct ComposeRequest {
  std::vector<RotationRep> rotations;
  RepOutput output;
};
/// R⁻¹.
struct InverseRequest {
  RotationRep rotation;
  RepOutput output;
};
/// v_A = R_AB · v_B for each vector (free vectors: rotated, not translated).
struct ApplyRequest {
  RotationRep rotation;
  std::vector<Eigen::Vector3d> vectors;
};
/// Rotation::Slerp(a, b, t) for each t in [0, 1]: the short arc.
struct SlerpRequest {
  RotationRep a;
  RotationRep b;
  std::vector<double> t;
  RepOutput output;
};
/// The geodesic angle of a⁻¹ · b, in [0, π] radians.
struct AngleRequest {
  RotationRep a;
  RotationRep b;
};
/// WeightedMean (scipy's Rotation.mean). No weights means all 1; weights given must be one per
/// rotation (an empty list is refused, like every empty list of the contract).
struct MeanRequest {
  std::vector<RotationRep> rotations;
  std::optional<std::vector<double>> weights;
  RepOutput output;
};
/// X = X_1 · X_2 · … · X_n.
struct ComposePosesRequest {
  std::vector<PoseRep> poses;
  RepOutput output;
};
/// X⁻¹ = (R⁻¹, −R⁻¹·p).
struct InversePoseRequest {
  PoseRep pose;
  RepOutput output;
};
/// tf2's interpolation for each t in [0, 1]: translation lerp, rotation slerp (RigidTransform::Interpolate).
struct InterpolateRequest {
  PoseRep a;
  PoseRep b;
  std::vector<double> t;
  RepOutput output;
};

using Request = std::variant<SetRequest, LookupRequest, CanTransformRequest, TransformPointRequest, FramesRequest,
                             ConvertRequest, ComposeRequest, InverseRequest, ApplyRequest, SlerpRequest, AngleRequest,
                             MeanRequest, ComposePosesRequest, InversePoseRequest, InterpolateRequest>;

/// Contract op names: "set", "lookup", "can_transform", "transform_point" (or "transform_pose"
/// when the input is a pose), "frames", "convert", "compose" (rotations or poses), "inverse"
/// (a rotation or a pose), "apply", "slerp", "angle", "mean", "interpolate".
std::string_view OpName(const Request& request);

// ---------------------------------------------------------------------------------------------
// Replies.

struct SetReply {};

/// X_target_source and the resolved stamp (the latest common time when 0 was asked).
struct LookupReply {
  StampedTransform transform;
};

/// `reason` is empty iff the transform is possible; otherwise it is the error a lookup would give.
struct CanTransformReply {
  std::optional<Error> reason;
  bool possible() const { return !reason.has_value(); }
};

/// A pose in the target frame: X_TQ, with a canonical unit quaternion (w >= 0).
struct PoseOutput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Rotation orientation;
};

/// The point (p_TQ) or pose (X_TQ) in the target frame, and the stamp of the transform used.
struct TransformPointReply {
  TimePoint stamp = kTimeZero;
  std::variant<Eigen::Vector3d, PoseOutput> output = Eigen::Vector3d::Zero();
};

struct FramesReply {
  std::vector<FrameInfo> frames;
};

/// The converted rotation; `gimbal_lock` is set when an Euler/RPY output met gimbal lock.
struct ConvertReply {
  RotationRep result;
  bool gimbal_lock = false;
};

// compose, inverse and mean answer with a ConvertReply: one rotation, written as convert writes it.

/// slerp: one rotation per t, in order.
struct RotationListReply {
  std::vector<ConvertReply> results;
};
/// apply: v_A = R · v_B for each input vector, in order.
struct VectorsReply {
  std::vector<Eigen::Vector3d> vectors;
};
/// angle: radians in [0, π].
struct AngleReply {
  double angle_rad = 0;
};
/// A result pose: translation (meters) and the rotation as written by RepOutput.
struct PoseResult {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  ConvertReply rotation;
};
/// compose (poses), inverse (a pose).
struct PoseReply {
  PoseResult pose;
};
/// interpolate: one pose per t, in order.
struct PoseListReply {
  std::vector<PoseResult> poses;
};

/// Each success payload, or the Error. Error is the first alternative, so a default-constructed
/// Reply is an error, never a silent success.
using Reply = std::variant<Error, SetReply, LookupReply, CanTransformReply, TransformPointReply, FramesReply,
                           ConvertReply, RotationListReply, VectorsReply, AngleReply, PoseReply, PoseListReply>;

inline bool IsError(const Reply& reply) { return std::holds_alternative<Error>(reply); }

// ---------------------------------------------------------------------------------------------

/// Gives `request` its meaning against `graph`: the one implementation shared by every transport.
///  - set: validates the quaternion (norm >= 1e-12, finite) and translation, then FrameGraph::Set.
///  - lookup: FrameGraph::Lookup (simple or time-travel form); errors pass through unchanged.
///  - can_transform: FrameGraph::CanTransform; never returns Error (false + reason instead).
///  - transform_point: Lookup, then applies X_TS to the point or pose.
///  - frames: FrameGraph::Frames().
///  - convert: ToRotation(from), then FromRotation(to, sequence, degrees).
///  - compose, inverse, apply, slerp, angle, mean, interpolate: ToRotation of every REP (errors
///    prefixed with its path, e.g. `rotations[1].quaternion: ...`), the lists checked (not empty,
///    at most kMaxAlgebraItems, t in [0, 1], weights as WeightedMean), then the algebra; each
///    result rotation through FromRotation as convert's.
/// Before any of that, every value from outside is checked, each error kInvalidArgument naming the
/// field by its contract path (docs/batch.md), so every transport gets the same texts:
///  - every number finite: `field "translation.x" must be finite, got nan` (the DDS wire can
///    carry NaN even though JSON cannot);
///  - every time not negative (`field "time" must not be negative, got -1.000000 s`) and within
///    what the DDS wire carries (ValidateWireTime: int32 seconds), so `batch --local` refuses what
///    the service would refuse.
/// A result that overflows to a non-finite number is kInvalidArgument. Thread-safety: as
/// FrameGraph's (Set is a write; everything else is a read). Never throws for any request value.
Reply Execute(FrameGraph& graph, const Request& request);

/// Execute's lookup in two halves, for a caller that looks up through a graph's direct entry
/// point instead (a client's shared-memory path, SegmentView::Lookup) and must reply as Execute:
///  - CheckLookupQuery: the checks on the query's values Execute makes first (times not
///    negative, within the wire's range; kInvalidArgument naming the field);
///  - LookupReplyFrom: the reply Execute makes of the graph's result (errors unchanged, a
///    composed translation that overflowed to a non-finite number kInvalidArgument).
/// So LookupReplyFrom(graph.Lookup(target, source, QueryTime::FromEdge(time))) after a passing
/// CheckLookupQuery is Execute's reply to that LookupRequest (without time travel).
Status CheckLookupQuery(const TransformQuery& query);
Reply LookupReplyFrom(Result<StampedTransform> X_TS);

}  // namespace framegraph::core
