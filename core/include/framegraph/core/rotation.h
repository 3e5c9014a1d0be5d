#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "framegraph/core/result.h"

namespace framegraph::core {

// Conventions (docs/conventions.md, which also lists the formula mistakes to avoid): right-handed
// frames, column vectors, active rotations (v_A = R_AB · v_B), Hamilton quaternions (ij = k) with
// components named w, x, y, z.

/// One of the 24 Euler sequences, in scipy's notation: three letters from {x,y,z}, no two
/// neighbours equal. Upper case ("ZYX") is intrinsic (rotating axes), lower case ("xyz") is
/// extrinsic (fixed axes); angle i belongs to letter i. So 'xyz'(a,b,c) == 'ZYX'(c,b,a) ==
/// Rz(c)·Ry(b)·Rx(a).
struct EulerSequence {
  std::array<int, 3> axes{};  ///< 0 = x, 1 = y, 2 = z, in the order the letters are written
  bool intrinsic = false;

  /// Parses "ZYX", "xyz", "ZXZ", ... Errors (kInvalidArgument) name the bad text and say why.
  static Result<EulerSequence> Parse(std::string_view text);
  /// The scipy spelling, e.g. "ZYX".
  std::string name() const;
  /// Proper Euler (first axis == last, e.g. ZXZ) as opposed to Tait–Bryan (all different).
  bool is_proper() const { return axes[0] == axes[2]; }

  friend bool operator==(const EulerSequence&, const EulerSequence&) = default;
};

/// Euler angles in radians, angle i about axis sequence.axes[i].
/// Canonical ranges on output: angles[0], angles[2] in [−π, π]; angles[1] in [−π/2, π/2]
/// (Tait–Bryan) or [0, π] (proper). At gimbal lock angles[2] is 0 and gimbal_lock is true.
///
/// Gimbal lock is declared when the middle angle is within kGimbalLockToleranceRad of its
/// singular value (±π/2 Tait–Bryan, 0 or π proper). The middle angle is then reported exactly at
/// that value, angles[2] is 0 and angles[0] carries the one defined combination (the sum or
/// difference of the first and third). The tolerance is deliberately tiny (unlike scipy's 1e-7):
/// this fold moves the rotation by up to the distance from the lock, so a tolerance of 1e-13
/// keeps every round trip within ~1e-13 rad. Exact-lock inputs (e.g. pitch = π/2 in double)
/// land ~1e-16 from the lock and are flagged. Just outside the tolerance the angles are returned unfolded; angles[0] and
/// angles[2] are then individually ill-conditioned (only their sum or difference is), but the
/// rotation they rebuild is still exact to ~1e-15 rad. Compare Euler outputs through the rotation.
inline constexpr double kGimbalLockToleranceRad = 1e-13;

struct EulerAngles {
  EulerSequence sequence;
  Eigen::Vector3d angles_rad = Eigen::Vector3d::Zero();
  bool gimbal_lock = false;
};

/// Roll-pitch-yaw in radians: R = Rz(yaw)·Ry(pitch)·Rx(roll), i.e. extrinsic x-y-z = intrinsic
/// Z-Y'-X'' (tf2's setRPY / getRPY, Drake's RollPitchYaw). Canonical output: roll, yaw in
/// [−π, π], pitch in [−π/2, π/2]; at gimbal lock (pitch = ±π/2) roll is 0 and gimbal_lock is set.
struct RollPitchYaw {
  double roll_rad = 0;
  double pitch_rad = 0;
  double yaw_rad = 0;
  bool gimbal_lock = false;
};

/// A unit axis and an angle in radians. Output form: angle in [0, π]; at angle 0 the axis is
/// (1, 0, 0) by convention.
struct AxisAngle {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double angle_rad = 0;
};

/// R_AB: the orientation of frame B in frame A. Stored as a unit quaternion with w >= 0, so two
/// Rotations that are the same rotation have (up to rounding) the same components.
///
/// Every factory validates its input and returns kInvalidArgument with a message that says what
/// was wrong and by how much:
///   - any non-finite number;
///   - a quaternion with norm < 1e-12 (any other quaternion is normalised);
///   - a matrix with max |RᵀR − I| > 1e-6, or det <= 0 (a near-rotation is re-orthonormalised);
///   - an axis of length < 1e-12;
///   - an unknown Euler sequence.
/// Conversions out are exact to ~1e-15 rad, including near gimbal lock and at and near 180°;
/// an Euler output flagged gimbal_lock is within ~1e-13 rad (see kGimbalLockToleranceRad).
/// Value type: copyable, movable, trivially destructible. Thread-compatible.
class Rotation {
 public:
  /// The identity.
  Rotation() = default;

  /// q_AB as Hamilton components w, x, y, z, any norm >= 1e-12 (it is normalised) and either
  /// sign (q and −q are the same rotation). Errors: non-finite component; norm < 1e-12.
  static Result<Rotation> FromQuaternion(double w, double x, double y, double z);
  /// Same as FromQuaternion(q.w(), q.x(), q.y(), q.z()).
  static Result<Rotation> FromQuaternion(const Eigen::Quaterniond& q_AB);
  /// R_AB, whose columns are B's unit axes expressed in A. Accepts near-rotations
  /// (max |RᵀR − I| <= 1e-6, det > 0): Shepperd's branching method, then normalising the
  /// quaternion, gives an exactly orthonormal result within ~the input's error of it.
  /// Errors: non-finite entry; max |RᵀR − I| > 1e-6 (message gives it); det <= 0 (gives det).
  static Result<Rotation> FromMatrix(const Eigen::Matrix3d& R_AB);
  /// Intrinsic (upper case): R = R_a1(angles[0])·R_a2(angles[1])·R_a3(angles[2]); extrinsic
  /// (lower case): R = R_a3(angles[2])·R_a2(angles[1])·R_a1(angles[0]). Any finite angles.
  /// Errors: non-finite angle; malformed sequence (axes out of range or neighbours equal).
  static Result<Rotation> FromEuler(const EulerSequence& sequence, const Eigen::Vector3d& angles_rad);
  /// As above, parsing the sequence first (see EulerSequence::Parse for its errors).
  static Result<Rotation> FromEuler(std::string_view sequence, const Eigen::Vector3d& angles_rad);
  /// R = Rz(yaw)·Ry(pitch)·Rx(roll) (tf2's setRPY). Any finite angles. Error: non-finite angle.
  static Result<Rotation> FromRollPitchYaw(double roll_rad, double pitch_rad, double yaw_rad);
  /// Right-handed rotation by angle_rad (any finite value) about `axis` (any length >= 1e-12;
  /// it is normalised). Errors: non-finite value; axis length < 1e-12 (message gives it).
  static Result<Rotation> FromAxisAngle(const Eigen::Vector3d& axis, double angle_rad);
  /// Rotation vector θ·u (radians, any finite length). The zero vector is the identity; small
  /// vectors use a series, so there is no division by ~0. Error: non-finite component.
  static Result<Rotation> FromRotationVector(const Eigen::Vector3d& rotation_vector);

  /// For hot paths whose input is already a unit quaternion (e.g. slerp output). Canonicalises
  /// the sign to w >= 0 but checks nothing else; the caller vouches for |q| = 1.
  static Rotation MakeUnchecked(const Eigen::Quaterniond& q_AB);

  /// Unit quaternion with w >= 0.
  const Eigen::Quaterniond& quaternion() const { return q_AB_; }
  /// Orthonormal to ~1e-15, det +1.
  Eigen::Matrix3d ToMatrix() const;
  /// Euler angles in `sequence` (precondition: a sequence from EulerSequence::Parse), by the
  /// atan2-only method of Bernardes & Viollet (2022) — no asin/acos of a matrix entry — so they
  /// rebuild this rotation to ~1e-15 rad up to the lock. Ranges and gimbal lock: see EulerAngles.
  EulerAngles ToEuler(const EulerSequence& sequence) const;
  /// As above, parsing the sequence first; errors as EulerSequence::Parse.
  Result<EulerAngles> ToEuler(std::string_view sequence) const;
  /// Same numbers as ToEuler("ZYX") read as (yaw, pitch, roll). At gimbal lock roll is 0 and
  /// yaw carries yaw − roll (pitch +π/2) or yaw + roll (pitch −π/2). (tf2's getRPY puts the 0 in
  /// yaw instead; both are the same rotation.)
  RollPitchYaw ToRollPitchYaw() const;
  /// Angle in [0, π] from 2·atan2(|v|, w); axis (1, 0, 0) for the identity.
  AxisAngle ToAxisAngle() const;
  /// θ·u with θ in [0, π].
  Eigen::Vector3d ToRotationVector() const;

  /// R_AC = R_AB * R_BC. Not renormalised (it is on the lookup hot path): |q| drifts by about
  /// 1e-16 per product, which is harmless over any realistic chain.
  Rotation operator*(const Rotation& R_BC) const;
  /// v_A = R_AB * v_B.
  Eigen::Vector3d operator*(const Eigen::Vector3d& v_B) const { return q_AB_ * v_B; }
  /// R_BA.
  Rotation inverse() const;

  /// Angle in [0, π] of this⁻¹ · other, computed as 2·atan2(|v|, |w|): accurate near 0 and π.
  double AngleTo(const Rotation& other) const;

  /// Spherical linear interpolation along the short path, fraction in [0, 1] (0 gives `a`,
  /// 1 gives `b`); fractions outside [0, 1] extrapolate along the same great circle.
  /// When a and b are exactly 180° apart (⟨q_a, q_b⟩ = 0) the short path is ambiguous; the path
  /// from q_a towards q_b as stored (w >= 0, no sign flip) is taken. Where the two are closer
  /// than ~1e-6 rad a normalised lerp is used, which is exact to double precision there.
  /// Cost: one acos, one sin/cos pair, one sqrt, one division; no allocation.
  static Rotation Slerp(const Rotation& a, const Rotation& b, double fraction);

 private:
  explicit Rotation(const Eigen::Quaterniond& q) : q_AB_(q) {}
  Eigen::Quaterniond q_AB_ = Eigen::Quaterniond::Identity();
};

/// The weighted chordal L2 mean of `rotations` (the one scipy's Rotation.mean computes): the
/// rotation R minimising Σ wᵢ ‖R − Rᵢ‖²_F, i.e. the unit quaternion q maximising Σ wᵢ ⟨q, qᵢ⟩²,
/// the eigenvector of the largest eigenvalue of Σ wᵢ qᵢ qᵢᵀ (so qᵢ's sign does not matter).
/// `weights` empty means all 1; otherwise one per rotation, each finite and >= 0, not all 0.
/// Errors (kInvalidArgument, naming `rotations` or `weights[i]`): no rotations; a weights list
/// of another length; a negative, non-finite or all-zero weight. When the largest eigenvalue is
/// not simple (e.g. two rotations 180° apart, equally weighted) the mean is not unique and one
/// of the minimisers is returned.
Result<Rotation> WeightedMean(std::span<const Rotation> rotations, std::span<const double> weights = {});

}  // namespace framegraph::core
