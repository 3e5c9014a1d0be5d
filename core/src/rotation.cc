#include "framegraph/core/rotation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Eigenvalues>

#include "framegraph/core/assert.h"
#include "framegraph/core/format.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::core {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMinQuaternionNorm = 1e-12;
constexpr double kMinAxisNorm = 1e-12;
constexpr double kMaxOrthonormalityError = 1e-6;

/// Raw Hamilton quaternion, w first. Used internally to keep the hot code free of Eigen's
/// expression machinery and of its (x, y, z, w) storage order.
struct Quat {
  double w, x, y, z;
};

Quat Multiply(const Quat& a, const Quat& b) {
  return Quat{a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
              a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
              a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
              a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

/// The unit quaternion of a rotation by `angle_rad` about coordinate axis `axis` (0, 1, 2).
Quat Elementary(int axis, double angle_rad) {
  const double half = 0.5 * angle_rad;
  const double s = std::sin(half);
  Quat q{std::cos(half), 0, 0, 0};
  if (axis == 0) q.x = s;
  else if (axis == 1) q.y = s;
  else q.z = s;
  return q;
}

double Component(const Quat& q, int axis) { return axis == 0 ? q.x : axis == 1 ? q.y : q.z; }

Eigen::Quaterniond ToEigen(const Quat& q) { return Eigen::Quaterniond(q.w, q.x, q.y, q.z); }
Quat FromEigen(const Eigen::Quaterniond& q) { return Quat{q.w(), q.x(), q.y(), q.z()}; }

/// Sign convention of Rotation's storage: w >= 0. (At |w| ~ 1e-17 the choice is arbitrary
/// but harmless: q and −q are the same rotation.)
Quat Canonical(const Quat& q) {
  if (q.w < 0) return Quat{-q.w, -q.x, -q.y, -q.z};
  return q;
}

/// Wraps an angle from (−2π, 2π] into [−π, π].
double WrapToPi(double angle_rad) {
  if (angle_rad > kPi) return angle_rad - 2 * kPi;
  if (angle_rad < -kPi) return angle_rad + 2 * kPi;
  return angle_rad;
}

std::string QuaternionText(double w, double x, double y, double z) {
  return "(w=" + FormatNumber(w) + " x=" + FormatNumber(x) + " y=" + FormatNumber(y) + " z=" + FormatNumber(z) + ")";
}

// Appended piece by piece: `"(" + std::string` makes g++ 12 at -O3 report a false -Wrestrict in
// std::string's operator+ (GCC bug 105329), and warnings are errors.
std::string VectorText(const Eigen::Vector3d& v) {
  std::string text = "(";
  text += FormatNumber(v.x());
  text += ", ";
  text += FormatNumber(v.y());
  text += ", ";
  text += FormatNumber(v.z());
  text += ')';
  return text;
}

/// Extrinsic Euler angles of the sequence axes (i, j, k), i.e. R = R_k(γ)·R_j(β)·R_i(α), from a
/// unit quaternion, with the atan2-only method of Bernardes & Viollet (2022, PLoS ONE 17(11)).
///
/// Idea (proper sequences, k == i, m the remaining axis, ε the parity of (i, j, m)): expanding
/// q = q_i(γ)·q_j(β)·q_i(α) gives, in half angles,
///   w = cos(β/2)·cos(θ₊), q_i = cos(β/2)·sin(θ₊), q_j = sin(β/2)·cos(θ₋), ε·q_m = sin(β/2)·sin(θ₋)
/// with θ₊ = (γ + α)/2, θ₋ = (γ − α)/2. So β/2 = atan2(|(q_j, ε q_m)|, |(w, q_i)|) and θ± are two
/// more atan2s: no asin/acos anywhere, hence full accuracy up to and at the lock. A Tait–Bryan
/// sequence (i, j, k) is first turned into the proper sequence (i, j, i) by a fixed 90° rotation
/// about j, which maps the quaternion components linearly (the a, b, c, d below) and shifts β by
/// π/2; the third angle then picks up the sign ε.
///
/// `zero_first` chooses which free angle is forced to 0 at gimbal lock: the user's third angle,
/// which is γ for an extrinsic sequence and α once an intrinsic one has been reversed.
struct ExtrinsicAngles {
  double alpha, beta, gamma;
  bool gimbal_lock;
};

ExtrinsicAngles ExtrinsicFromQuaternion(const Quat& q, int i, int j, int k, bool zero_first) {
  const bool proper = (i == k);
  if (proper) k = 3 - i - j;
  const double eps = static_cast<double>((i - j) * (j - k) * (k - i) / 2);  // +1 or −1
  const double qi = Component(q, i);
  const double qj = Component(q, j);
  const double qk = eps * Component(q, k);
  double a, b, c, d;
  if (proper) {
    a = q.w;
    b = qi;
    c = qj;
    d = qk;
  } else {
    a = q.w - qj;
    b = qi + qk;
    c = qj + q.w;
    d = qk - qi;
  }
  const double n_ab = std::sqrt(a * a + b * b);  // ∝ cos(β'/2)
  const double n_cd = std::sqrt(c * c + d * d);  // ∝ sin(β'/2)
  double half_beta = std::atan2(n_cd, n_ab);
  // Distances from the two singular values of β', each computed without cancellation.
  const bool lock_low = 2 * half_beta <= kGimbalLockToleranceRad;
  const bool lock_high = 2 * std::atan2(n_ab, n_cd) <= kGimbalLockToleranceRad;
  double alpha, gamma;
  if (lock_low) {
    // θ₋ is undefined; only θ₊ = (γ + α)/2 is. Put all of it into the angle we keep.
    // β' is snapped to its singular value too: the rotation then moves by about the distance
    // from the lock (keeping β' would double that).
    const double theta_plus = std::atan2(b, a);
    alpha = zero_first ? 0 : 2 * theta_plus;
    gamma = zero_first ? 2 * theta_plus : 0;
    half_beta = 0;
  } else if (lock_high) {
    // θ₊ is undefined; only θ₋ = (γ − α)/2 is.
    const double theta_minus = std::atan2(d, c);
    alpha = zero_first ? 0 : -2 * theta_minus;
    gamma = zero_first ? 2 * theta_minus : 0;
    half_beta = 0.5 * kPi;
  } else {
    const double theta_plus = std::atan2(b, a);
    const double theta_minus = std::atan2(d, c);
    alpha = theta_plus - theta_minus;
    gamma = theta_plus + theta_minus;
  }
  double beta = 2 * half_beta;
  if (!proper) {
    gamma *= eps;
    beta -= 0.5 * kPi;
  }
  // "+ 0.0" turns a −0 (from eps·0) into +0, so a locked angle reads exactly 0.
  return ExtrinsicAngles{WrapToPi(alpha) + 0.0, beta, WrapToPi(gamma) + 0.0, lock_low || lock_high};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// EulerSequence

Result<EulerSequence> EulerSequence::Parse(std::string_view text) {
  std::string quoted = "\"";  // appended, not operator+: see VectorText
  quoted += text;
  quoted += '"';
  if (text.size() != 3) {
    return InvalidArgument("unknown Euler sequence " + quoted + ": expected 3 letters from xyz or XYZ, got " +
                           std::to_string(text.size()));
  }
  EulerSequence sequence;
  int upper = 0;
  for (std::size_t n = 0; n < 3; ++n) {
    const char letter = text[n];
    int axis = -1;
    switch (letter) {
      case 'x': case 'X': axis = 0; break;
      case 'y': case 'Y': axis = 1; break;
      case 'z': case 'Z': axis = 2; break;
      default:
        return InvalidArgument("unknown Euler sequence " + quoted + ": letter '" + std::string(1, letter) +
                               "' is not one of x, y, z (or X, Y, Z)");
    }
    if (letter == 'X' || letter == 'Y' || letter == 'Z') ++upper;
    sequence.axes[n] = axis;
  }
  if (upper != 0 && upper != 3) {
    return InvalidArgument("unknown Euler sequence " + quoted +
                           ": mix of upper and lower case (upper = intrinsic, lower = extrinsic)");
  }
  if (sequence.axes[0] == sequence.axes[1] || sequence.axes[1] == sequence.axes[2]) {
    return InvalidArgument("unknown Euler sequence " + quoted + ": neighbouring axes must differ");
  }
  sequence.intrinsic = (upper == 3);
  return sequence;
}

std::string EulerSequence::name() const {
  std::string text(3, '?');
  for (std::size_t n = 0; n < 3; ++n) {
    const int axis = axes[n];
    const char base = intrinsic ? 'X' : 'x';
    text[n] = (axis >= 0 && axis <= 2) ? static_cast<char>(base + axis) : '?';
  }
  return text;
}

// ---------------------------------------------------------------------------------------------
// Rotation: factories

Result<Rotation> Rotation::FromQuaternion(double w, double x, double y, double z) {
  if (!std::isfinite(w) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
    return InvalidArgument("non-finite value in quaternion " + QuaternionText(w, x, y, z));
  }
  // Scale first so that neither huge nor tiny components over/underflow in the sum of squares.
  const double scale = std::max({std::abs(w), std::abs(x), std::abs(y), std::abs(z)});
  double norm = 0;
  if (scale > 0) {
    const double sw = w / scale, sx = x / scale, sy = y / scale, sz = z / scale;
    norm = scale * std::sqrt(sw * sw + sx * sx + sy * sy + sz * sz);
  }
  if (norm < kMinQuaternionNorm) {
    return InvalidArgument("quaternion norm " + FormatNumber(norm) + " is below " + FormatNumber(kMinQuaternionNorm) +
                           "; cannot normalise " + QuaternionText(w, x, y, z));
  }
  const double inv = 1.0 / norm;
  return Rotation(ToEigen(Canonical(Quat{w * inv, x * inv, y * inv, z * inv})));
}

Result<Rotation> Rotation::FromQuaternion(const Eigen::Quaterniond& q_AB) {
  return FromQuaternion(q_AB.w(), q_AB.x(), q_AB.y(), q_AB.z());
}

Result<Rotation> Rotation::FromMatrix(const Eigen::Matrix3d& R_AB) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(R_AB(r, c))) {
        return InvalidArgument("non-finite value in rotation matrix: R(" + std::to_string(r) + ", " +
                               std::to_string(c) + ") = " + FormatNumber(R_AB(r, c)));
      }
    }
  }
  const double orthonormality_error = (R_AB.transpose() * R_AB - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orthonormality_error <= kMaxOrthonormalityError)) {
    return InvalidArgument("matrix is not orthonormal: max |RᵀR − I| = " + FormatNumber(orthonormality_error) +
                           " exceeds " + FormatNumber(kMaxOrthonormalityError));
  }
  const double det = R_AB.determinant();
  if (det <= 0) {
    return InvalidArgument("matrix is not a rotation: det = " + FormatNumber(det) +
                           " (a rotation has det +1; det −1 is a reflection)");
  }
  // Shepperd's branching method: divide by the largest of 4w², 4x², 4y², 4z² so that the
  // pivot is at least 1/2 and nothing cancels, which the trace-only formula does near 180°.
  const double r00 = R_AB(0, 0), r11 = R_AB(1, 1), r22 = R_AB(2, 2);
  const double trace = r00 + r11 + r22;
  Quat q{};
  if (trace >= r00 && trace >= r11 && trace >= r22) {
    const double t = std::sqrt(1 + trace);  // = 2|w|
    const double f = 0.5 / t;
    q = Quat{0.5 * t, (R_AB(2, 1) - R_AB(1, 2)) * f, (R_AB(0, 2) - R_AB(2, 0)) * f, (R_AB(1, 0) - R_AB(0, 1)) * f};
  } else if (r00 >= r11 && r00 >= r22) {
    const double t = std::sqrt(1 + r00 - r11 - r22);  // = 2|x|
    const double f = 0.5 / t;
    q = Quat{(R_AB(2, 1) - R_AB(1, 2)) * f, 0.5 * t, (R_AB(0, 1) + R_AB(1, 0)) * f, (R_AB(0, 2) + R_AB(2, 0)) * f};
  } else if (r11 >= r22) {
    const double t = std::sqrt(1 - r00 + r11 - r22);  // = 2|y|
    const double f = 0.5 / t;
    q = Quat{(R_AB(0, 2) - R_AB(2, 0)) * f, (R_AB(0, 1) + R_AB(1, 0)) * f, 0.5 * t, (R_AB(1, 2) + R_AB(2, 1)) * f};
  } else {
    const double t = std::sqrt(1 - r00 - r11 + r22);  // = 2|z|
    const double f = 0.5 / t;
    q = Quat{(R_AB(1, 0) - R_AB(0, 1)) * f, (R_AB(0, 2) + R_AB(2, 0)) * f, (R_AB(1, 2) + R_AB(2, 1)) * f, 0.5 * t};
  }
  // For a near-rotation (error up to 1e-6) q is not quite unit; normalising it is what makes
  // the stored rotation, and every matrix made from it, orthonormal to rounding.
  const double inv = 1.0 / std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return Rotation(ToEigen(Canonical(Quat{q.w * inv, q.x * inv, q.y * inv, q.z * inv})));
}

Result<Rotation> Rotation::FromEuler(const EulerSequence& sequence, const Eigen::Vector3d& angles_rad) {
  for (const int axis : sequence.axes) {
    if (axis < 0 || axis > 2) {
      return InvalidArgument("unknown Euler sequence \"" + sequence.name() + "\": axis index out of range");
    }
  }
  if (sequence.axes[0] == sequence.axes[1] || sequence.axes[1] == sequence.axes[2]) {
    return InvalidArgument("unknown Euler sequence \"" + sequence.name() + "\": neighbouring axes must differ");
  }
  if (!angles_rad.allFinite()) {
    return InvalidArgument("non-finite Euler angle in " + sequence.name() + " " + VectorText(angles_rad));
  }
  const Quat q1 = Elementary(sequence.axes[0], angles_rad[0]);
  const Quat q2 = Elementary(sequence.axes[1], angles_rad[1]);
  const Quat q3 = Elementary(sequence.axes[2], angles_rad[2]);
  // Intrinsic: R = R_a1·R_a2·R_a3. Extrinsic: R = R_a3·R_a2·R_a1.
  const Quat q = sequence.intrinsic ? Multiply(Multiply(q1, q2), q3) : Multiply(Multiply(q3, q2), q1);
  return Rotation(ToEigen(Canonical(q)));
}

Result<Rotation> Rotation::FromEuler(std::string_view sequence, const Eigen::Vector3d& angles_rad) {
  Result<EulerSequence> parsed = EulerSequence::Parse(sequence);
  if (!parsed) return std::move(parsed).error();
  return FromEuler(*parsed, angles_rad);
}

Result<Rotation> Rotation::FromRollPitchYaw(double roll_rad, double pitch_rad, double yaw_rad) {
  if (!std::isfinite(roll_rad) || !std::isfinite(pitch_rad) || !std::isfinite(yaw_rad)) {
    return InvalidArgument("non-finite value in roll-pitch-yaw (roll=" + FormatNumber(roll_rad) +
                           " pitch=" + FormatNumber(pitch_rad) + " yaw=" + FormatNumber(yaw_rad) + ")");
  }
  // R = Rz(yaw)·Ry(pitch)·Rx(roll).
  const Quat q = Multiply(Multiply(Elementary(2, yaw_rad), Elementary(1, pitch_rad)), Elementary(0, roll_rad));
  return Rotation(ToEigen(Canonical(q)));
}

Result<Rotation> Rotation::FromAxisAngle(const Eigen::Vector3d& axis, double angle_rad) {
  if (!axis.allFinite() || !std::isfinite(angle_rad)) {
    return InvalidArgument("non-finite value in axis-angle: axis " + VectorText(axis) + ", angle " +
                           FormatNumber(angle_rad));
  }
  // std::hypot, not Eigen's stableNorm: stableNorm's rounding depends on the vector's address
  // alignment (it splits at the first aligned coefficient), so the same axis gave different last
  // bits in framegraphd and in `batch --local`. hypot is overflow-safe and deterministic.
  const double norm = std::hypot(axis.x(), axis.y(), axis.z());
  if (norm < kMinAxisNorm) {
    return InvalidArgument("rotation axis length " + FormatNumber(norm) + " is below " + FormatNumber(kMinAxisNorm) +
                           "; cannot normalise " + VectorText(axis));
  }
  const double half = 0.5 * angle_rad;
  const double s = std::sin(half) / norm;
  return Rotation(ToEigen(Canonical(Quat{std::cos(half), s * axis.x(), s * axis.y(), s * axis.z()})));
}

Result<Rotation> Rotation::FromRotationVector(const Eigen::Vector3d& rotation_vector) {
  if (!rotation_vector.allFinite()) {
    return InvalidArgument("non-finite value in rotation vector " + VectorText(rotation_vector));
  }
  const double theta = std::hypot(rotation_vector.x(), rotation_vector.y(), rotation_vector.z());  // see FromAxisAngle
  // q = (cos(θ/2), sin(θ/2)/θ · v). sin(θ/2)/θ is evaluated by its Taylor series near 0, so
  // the zero vector and tiny vectors need no division.
  double sinc_half;  // sin(θ/2)/θ
  if (theta < 1e-4) {
    const double t2 = theta * theta;
    sinc_half = 0.5 * (1 - t2 / 24 * (1 - t2 / 80));  // next term θ⁶/322560 < 1e-29
  } else {
    sinc_half = std::sin(0.5 * theta) / theta;
  }
  const Eigen::Vector3d v = sinc_half * rotation_vector;
  return Rotation(ToEigen(Canonical(Quat{std::cos(0.5 * theta), v.x(), v.y(), v.z()})));
}

Rotation Rotation::MakeUnchecked(const Eigen::Quaterniond& q_AB) {
  // The caller vouches for a unit quaternion. Lookups compose up to 1000 links (tf2's depth
  // limit) of unit quaternions without renormalising, drifting ~1e-16 per product and ~1e-13 per
  // slerp; 1e-9 on |q|² − 1 leaves that room and still catches a raw, unnormalised input.
  FRAMEGRAPH_ASSERT(std::abs(q_AB.squaredNorm() - 1.0) <= 1e-9);
  return Rotation(ToEigen(Canonical(FromEigen(q_AB))));
}

// ---------------------------------------------------------------------------------------------
// Rotation: conversions out

Eigen::Matrix3d Rotation::ToMatrix() const {
  const double w = q_AB_.w(), x = q_AB_.x(), y = q_AB_.y(), z = q_AB_.z();
  const double xx = x * x, yy = y * y, zz = z * z;
  const double xy = x * y, xz = x * z, yz = y * z;
  const double wx = w * x, wy = w * y, wz = w * z;
  Eigen::Matrix3d R;
  R << 1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),  //
      2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),   //
      2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy);
  return R;
}

EulerAngles Rotation::ToEuler(const EulerSequence& sequence) const {
  const Quat q = FromEigen(q_AB_);
  const auto& s = sequence.axes;
  EulerAngles out;
  out.sequence = sequence;
  if (sequence.intrinsic) {
    // Intrinsic A-B-C by (a1, a2, a3) is extrinsic c-b-a by (a3, a2, a1).
    const ExtrinsicAngles e = ExtrinsicFromQuaternion(q, s[2], s[1], s[0], /*zero_first=*/true);
    out.angles_rad = Eigen::Vector3d(e.gamma, e.beta, e.alpha);
    out.gimbal_lock = e.gimbal_lock;
  } else {
    const ExtrinsicAngles e = ExtrinsicFromQuaternion(q, s[0], s[1], s[2], /*zero_first=*/false);
    out.angles_rad = Eigen::Vector3d(e.alpha, e.beta, e.gamma);
    out.gimbal_lock = e.gimbal_lock;
  }
  return out;
}

Result<EulerAngles> Rotation::ToEuler(std::string_view sequence) const {
  Result<EulerSequence> parsed = EulerSequence::Parse(sequence);
  if (!parsed) return std::move(parsed).error();
  return ToEuler(*parsed);
}

RollPitchYaw Rotation::ToRollPitchYaw() const {
  // Rz(yaw)·Ry(pitch)·Rx(roll) is intrinsic Z-Y-X by (yaw, pitch, roll); its third angle, the
  // one set to 0 at the lock, is roll.
  const ExtrinsicAngles e = ExtrinsicFromQuaternion(FromEigen(q_AB_), 0, 1, 2, /*zero_first=*/true);
  return RollPitchYaw{e.alpha, e.beta, e.gamma, e.gimbal_lock};
}

AxisAngle Rotation::ToAxisAngle() const {
  const Eigen::Vector3d v = q_AB_.vec();
  const double n = v.norm();
  AxisAngle out;
  if (n == 0) return out;  // identity: axis (1, 0, 0), angle 0
  out.axis = v / n;
  out.angle_rad = 2 * std::atan2(n, std::abs(q_AB_.w()));
  if (q_AB_.w() < 0) out.axis = -out.axis;  // only reachable through a −0 sign; keeps θ in [0, π]
  return out;
}

Eigen::Vector3d Rotation::ToRotationVector() const {
  const Eigen::Vector3d v = q_AB_.vec();
  const double n = v.norm();
  const double w = std::abs(q_AB_.w());
  const double sign = q_AB_.w() < 0 ? -1.0 : 1.0;
  // θ·u = 2·atan2(n, w)/n · v. For n ≪ w use atan(t) = t − t³/3 + t⁵/5 (t = n/w) instead of the
  // ratio so that n → 0 is smooth and exact.
  if (n < 1e-6 * w) {
    const double t2 = (n / w) * (n / w);
    return sign * (2 / w) * (1 - t2 / 3 * (1 - 0.6 * t2)) * v;
  }
  return sign * (2 * std::atan2(n, w) / n) * v;
}

// ---------------------------------------------------------------------------------------------
// Rotation: algebra

Rotation Rotation::operator*(const Rotation& R_BC) const {
  return Rotation(ToEigen(Canonical(Multiply(FromEigen(q_AB_), FromEigen(R_BC.q_AB_)))));
}

Rotation Rotation::inverse() const {
  // The conjugate keeps w, so it is already canonical.
  return Rotation(Eigen::Quaterniond(q_AB_.w(), -q_AB_.x(), -q_AB_.y(), -q_AB_.z()));
}

double Rotation::AngleTo(const Rotation& other) const {
  const Quat a = FromEigen(q_AB_);
  const Quat b = FromEigen(other.q_AB_);
  const Quat rel = Multiply(Quat{a.w, -a.x, -a.y, -a.z}, b);
  const double n = std::sqrt(rel.x * rel.x + rel.y * rel.y + rel.z * rel.z);
  return 2 * std::atan2(n, std::abs(rel.w));
}

Rotation Rotation::Slerp(const Rotation& a, const Rotation& b, double fraction) {
  // Exact endpoints for free: lookups at a sample's own stamp hit these.
  if (fraction == 0) return a;
  if (fraction == 1) return b;
  const Quat qa = FromEigen(a.q_AB_);
  Quat qb = FromEigen(b.q_AB_);
  double d = qa.w * qb.w + qa.x * qb.x + qa.y * qb.y + qa.z * qb.z;  // cos φ, φ the 4D angle
  if (d < 0) {  // short path; at d == 0 (exactly 180° apart) qb is kept as stored
    d = -d;
    qb = Quat{-qb.w, -qb.x, -qb.y, -qb.z};
  }
  const double sin_phi_sq = (1 - d) * (1 + d);
  double wa, wb;
  if (sin_phi_sq < 1e-12) {
    // φ < 1e-6: lerp then normalise. Its angular error is O(φ³) < 1e-18 rad.
    wa = 1 - fraction;
    wb = fraction;
    const Quat q{wa * qa.w + wb * qb.w, wa * qa.x + wb * qb.x, wa * qa.y + wb * qb.y, wa * qa.z + wb * qb.z};
    const double inv = 1.0 / std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    return Rotation(ToEigen(Canonical(Quat{q.w * inv, q.x * inv, q.y * inv, q.z * inv})));
  }
  // q = sin((1−t)φ)/sin φ · qa + sin(tφ)/sin φ · qb, with sin((1−t)φ) = sin φ cos(tφ) − cos φ sin(tφ)
  // so that one sin/cos pair serves both weights. An error δ in φ (acos is coarse near d = 1)
  // changes the weights only by O(φ·δ) ≈ 1e-16, since both tend to the lerp weights.
  const double sin_phi = std::sqrt(sin_phi_sq);
  const double phi = std::acos(d);
  const double t_phi = fraction * phi;
  const double sin_t = std::sin(t_phi);
  const double cos_t = std::cos(t_phi);
  wb = sin_t / sin_phi;
  wa = cos_t - d * wb;
  return Rotation(ToEigen(Canonical(
      Quat{wa * qa.w + wb * qb.w, wa * qa.x + wb * qb.x, wa * qa.y + wb * qb.y, wa * qa.z + wb * qb.z})));
}

Result<Rotation> WeightedMean(std::span<const Rotation> rotations, std::span<const double> weights) {
  if (rotations.empty()) return InvalidArgument("field \"rotations\" must hold at least one rotation, got none");
  if (!weights.empty() && weights.size() != rotations.size()) {
    return InvalidArgument(StrCat("field \"weights\" must hold one weight per rotation: ", std::to_string(weights.size()),
                                  " weights for ", std::to_string(rotations.size()), " rotations"));
  }
  Eigen::Matrix4d K = Eigen::Matrix4d::Zero();
  double total = 0;
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const std::string field = StrCat("weights[", std::to_string(i), "]");
    if (!std::isfinite(w)) return InvalidArgument(StrCat("field \"", field, "\" must be finite, got ", FormatNumber(w)));
    if (w < 0) return InvalidArgument(StrCat("field \"", field, "\" must not be negative, got ", FormatNumber(w)));
    const Eigen::Quaterniond& q = rotations[i].quaternion();
    const Eigen::Vector4d v(q.w(), q.x(), q.y(), q.z());
    K.noalias() += w * v * v.transpose();
    total += w;
  }
  if (!(total > 0)) return InvalidArgument("field \"weights\" must not be all zero");
  // Eigenvalues come in increasing order: the last eigenvector is the mean.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(K);
  const Eigen::Vector4d q = solver.eigenvectors().col(3);
  return Rotation::FromQuaternion(q(0), q(1), q(2), q(3));
}

}  // namespace framegraph::core
