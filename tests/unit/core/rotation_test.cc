#include "framegraph/core/rotation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "framegraph/core/result.h"
#include "framegraph/core/rigid_transform.h"

namespace framegraph::core {
namespace {

// Everything "expected" in this file is built from the elementary rotations below, written out
// from the corrected formulas of docs/conventions.md ("Elementary rotations"), never from the library.

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;  // rad, on the angle of R_expected⁻¹·R_got

Eigen::Matrix3d Rx(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}
Eigen::Matrix3d Ry(double b) {
  const double c = std::cos(b), s = std::sin(b);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}
Eigen::Matrix3d Rz(double g) {
  const double c = std::cos(g), s = std::sin(g);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}
Eigen::Matrix3d Elementary(char letter, double angle) {
  switch (letter) {
    case 'x': case 'X': return Rx(angle);
    case 'y': case 'Y': return Ry(angle);
    default: return Rz(angle);
  }
}

/// Intrinsic (upper case) = R_a1·R_a2·R_a3; extrinsic (lower case) = R_a3·R_a2·R_a1.
Eigen::Matrix3d ExpectedEuler(const std::string& seq, const Eigen::Vector3d& angles) {
  const Eigen::Matrix3d R1 = Elementary(seq[0], angles[0]);
  const Eigen::Matrix3d R2 = Elementary(seq[1], angles[1]);
  const Eigen::Matrix3d R3 = Elementary(seq[2], angles[2]);
  const bool intrinsic = std::isupper(static_cast<unsigned char>(seq[0])) != 0;
  return intrinsic ? Eigen::Matrix3d(R1 * R2 * R3) : Eigen::Matrix3d(R3 * R2 * R1);
}

/// Rodrigues: R = I + sin θ K + (1 − cos θ) K², K the cross-product matrix of the unit axis.
Eigen::Matrix3d ExpectedAxisAngle(const Eigen::Vector3d& axis, double angle) {
  const Eigen::Vector3d u = axis.normalized();
  Eigen::Matrix3d K;
  K << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  return Eigen::Matrix3d::Identity() + std::sin(angle) * K + (1 - std::cos(angle)) * K * K;
}

/// Matrix of a unit Hamilton quaternion, written out independently of the library.
Eigen::Matrix3d ExpectedFromQuaternion(double w, double x, double y, double z) {
  Eigen::Matrix3d R;
  R << w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x),    //
      2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z;
  return R;
}

/// Angle of A⁻¹·B for (near-)orthonormal A, B: atan2(sin, cos) read off the relative matrix, so
/// it is accurate near 0 and near π alike (acos of the trace is not).
double AngleBetween(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Matrix3d M = A.transpose() * B;
  const Eigen::Vector3d vee(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
  return std::atan2(0.5 * vee.norm(), 0.5 * (M.trace() - 1));
}

double OrthonormalityError(const Eigen::Matrix3d& R) {
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

/// Largest error seen by the property tests in this process (printed by the tests).
double g_max_error = 0;
double Track(double error) {
  g_max_error = std::max(g_max_error, error);
  return error;
}

const std::vector<std::string>& AllSequences() {
  static const std::vector<std::string> kSeqs = {
      "xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
      "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};
  return kSeqs;
}

bool IsProper(const std::string& seq) { return seq[0] == seq[2]; }

Eigen::Vector3d RandomUnitVector(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (v.norm() < 1e-3);
  return v.normalized();
}

/// The sample set every conversion is checked on, as independently built matrices.
struct Sample {
  std::string label;
  Eigen::Matrix3d R;
};

std::vector<Sample> Samples() {
  std::vector<Sample> out;
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  out.push_back({"identity", Eigen::Matrix3d::Identity()});
  for (int n = 0; n < 200; ++n) {
    out.push_back({"random", ExpectedAxisAngle(RandomUnitVector(rng), std::abs(angle(rng)))});
  }
  for (const double tiny : {1e-9, 1e-14, -1e-9}) {
    for (int n = 0; n < 5; ++n) out.push_back({"tiny", ExpectedAxisAngle(RandomUnitVector(rng), tiny)});
    for (int axis = 0; axis < 3; ++axis) {
      out.push_back({"tiny-coord", ExpectedAxisAngle(Eigen::Vector3d::Unit(axis), tiny)});
    }
  }
  for (const double big : {kPi, kPi - 1e-9, kPi + 1e-9, kPi - 1e-14}) {
    for (int n = 0; n < 5; ++n) out.push_back({"half-turn", ExpectedAxisAngle(RandomUnitVector(rng), big)});
    for (int axis = 0; axis < 3; ++axis) {
      out.push_back({"half-turn-coord", ExpectedAxisAngle(Eigen::Vector3d::Unit(axis), big)});
      out.push_back({"half-turn-coord", ExpectedAxisAngle(-Eigen::Vector3d::Unit(axis), big)});
    }
    out.push_back({"half-turn-diag", ExpectedAxisAngle(Eigen::Vector3d(1, 1, 0), big)});
    out.push_back({"half-turn-diag", ExpectedAxisAngle(Eigen::Vector3d(1, -1, 1), big)});
  }
  // Exact and near gimbal lock of every sequence.
  for (const std::string& seq : AllSequences()) {
    const std::vector<double> locks = IsProper(seq) ? std::vector<double>{0, kPi} : std::vector<double>{kPi / 2, -kPi / 2};
    for (const double lock : locks) {
      for (const double offset : {0.0, 1e-10, -1e-10, 1e-8, -1e-8}) {
        out.push_back({"lock-" + seq, ExpectedEuler(seq, Eigen::Vector3d(angle(rng), lock + offset, angle(rng)))});
      }
    }
  }
  return out;
}

void ExpectUnitCanonical(const Rotation& R, const std::string& where) {
  const Eigen::Quaterniond& q = R.quaternion();
  EXPECT_NEAR(q.norm(), 1.0, 1e-15) << where;
  EXPECT_GE(q.w(), 0.0) << where;
  const Eigen::Matrix3d M = R.ToMatrix();
  EXPECT_LE(OrthonormalityError(M), kTol) << where;
  EXPECT_NEAR(M.determinant(), 1.0, kTol) << where;
}

void ExpectCanonicalEuler(const EulerAngles& e, const std::string& seq, const std::string& where) {
  const double slack = 1e-15;
  EXPECT_LE(std::abs(e.angles_rad[0]), kPi + slack) << where;
  EXPECT_LE(std::abs(e.angles_rad[2]), kPi + slack) << where;
  if (IsProper(seq)) {
    EXPECT_GE(e.angles_rad[1], -slack) << where;
    EXPECT_LE(e.angles_rad[1], kPi + slack) << where;
  } else {
    EXPECT_LE(std::abs(e.angles_rad[1]), kPi / 2 + slack) << where;
  }
  if (e.gimbal_lock) {
    EXPECT_EQ(e.angles_rad[2], 0.0) << where;
  }
}

// ---------------------------------------------------------------------------------------------
// Parsing

TEST(EulerSequenceTest, ParsesAll24AndSpellsThemBack) {
  for (const std::string& seq : AllSequences()) {
    const Result<EulerSequence> s = EulerSequence::Parse(seq);
    ASSERT_TRUE(s.ok()) << seq;
    EXPECT_EQ(s->name(), seq);
    EXPECT_EQ(s->intrinsic, std::isupper(static_cast<unsigned char>(seq[0])) != 0);
    EXPECT_EQ(s->is_proper(), IsProper(seq));
  }
  const EulerSequence zyx = *EulerSequence::Parse("ZYX");
  EXPECT_EQ(zyx.axes, (std::array<int, 3>{2, 1, 0}));
  EXPECT_TRUE(zyx.intrinsic);
}

TEST(EulerSequenceTest, RejectsBadSequencesSayingWhy) {
  struct Case {
    const char* text;
    const char* needle;
  };
  for (const Case& c : {Case{"ZZY", "neighbouring axes must differ"}, Case{"xyy", "neighbouring axes must differ"},
                        Case{"XyZ", "mix of upper and lower case"}, Case{"xy", "expected 3 letters"},
                        Case{"xyzx", "expected 3 letters"}, Case{"", "expected 3 letters"},
                        Case{"xaz", "'a' is not one of"}}) {
    const Result<EulerSequence> s = EulerSequence::Parse(c.text);
    ASSERT_FALSE(s.ok()) << c.text;
    EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(s.error().message.find(c.needle), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find(std::string("\"") + c.text + "\""), std::string::npos) << s.error().message;
  }
  const Result<EulerAngles> e = Rotation().ToEuler("xYz");
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().code, ErrorCode::kInvalidArgument);
  const Result<EulerAngles> ok = Rotation::FromRollPitchYaw(0.1, 0.2, 0.3)->ToEuler("xyz");
  ASSERT_TRUE(ok.ok());
  EXPECT_LE((ok->angles_rad - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
  const Result<Rotation> r = Rotation::FromEuler("ZZY", Eigen::Vector3d::Zero());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "unknown Euler sequence \"ZZY\": neighbouring axes must differ");
}

// ---------------------------------------------------------------------------------------------
// Known values

TEST(RotationTest, RollPitchYawMatchesTf2SetRpy) {
  const Rotation R = *Rotation::FromRollPitchYaw(0.1, 0.2, 0.3);
  const Eigen::Quaterniond& q = R.quaternion();
  EXPECT_NEAR(q.x(), 0.034271, 1e-6);
  EXPECT_NEAR(q.y(), 0.106021, 1e-6);
  EXPECT_NEAR(q.z(), 0.143572, 1e-6);
  EXPECT_NEAR(q.w(), 0.983347, 1e-6);
  EXPECT_LE(AngleBetween(R.ToMatrix(), Rz(0.3) * Ry(0.2) * Rx(0.1)), kTol);
}

TEST(RotationTest, ExtrinsicXyzEqualsIntrinsicZyxReversed) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int n = 0; n < 50; ++n) {
    const double a = angle(rng), b = angle(rng), c = angle(rng);
    const Rotation e = *Rotation::FromEuler("xyz", Eigen::Vector3d(a, b, c));
    const Rotation i = *Rotation::FromEuler("ZYX", Eigen::Vector3d(c, b, a));
    const Rotation rpy = *Rotation::FromRollPitchYaw(a, b, c);
    EXPECT_LE(e.AngleTo(i), kTol);
    EXPECT_LE(e.AngleTo(rpy), kTol);
    // Intrinsic X-Y-Z is a different rotation (docs/conventions.md, "Euler angles").
    EXPECT_GT(e.AngleTo(*Rotation::FromEuler("XYZ", Eigen::Vector3d(a, b, c))), 1e-6);
  }
}

TEST(RotationTest, ElementaryRotationsAreActive) {
  // 90° about z takes x to y (active, right-handed).
  const Rotation R = *Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), kPi / 2);
  EXPECT_LE((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_NEAR(R.quaternion().w(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(R.quaternion().z(), std::sqrt(0.5), 1e-15);
  const Rotation R_y = *Rotation::FromAxisAngle(Eigen::Vector3d::UnitY(), 0.7);
  EXPECT_LE((R_y.ToMatrix() - Ry(0.7)).cwiseAbs().maxCoeff(), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Property tests over the sample set

TEST(RotationPropertyTest, MatrixQuaternionRoundTrip) {
  g_max_error = 0;
  for (const Sample& s : Samples()) {
    const Result<Rotation> R = Rotation::FromMatrix(s.R);
    ASSERT_TRUE(R.ok()) << s.label << ": " << R.error().message;
    ExpectUnitCanonical(*R, s.label);
    EXPECT_LE(Track(AngleBetween(s.R, R->ToMatrix())), kTol) << s.label;
    const Eigen::Quaterniond& q = R->quaternion();
    EXPECT_LE(Track(AngleBetween(s.R, ExpectedFromQuaternion(q.w(), q.x(), q.y(), q.z()))), kTol) << s.label;
    // Quaternion in, both signs.
    for (const double sign : {1.0, -1.0}) {
      const Result<Rotation> Q = Rotation::FromQuaternion(sign * q.w(), sign * q.x(), sign * q.y(), sign * q.z());
      ASSERT_TRUE(Q.ok());
      ExpectUnitCanonical(*Q, s.label);
      EXPECT_LE(Track(AngleBetween(s.R, Q->ToMatrix())), kTol) << s.label;
    }
  }
  std::cout << "max error matrix/quaternion: " << g_max_error << " rad\n";
}

TEST(RotationPropertyTest, EulerAll24RoundTrip) {
  g_max_error = 0;
  const std::vector<Sample> samples = Samples();
  for (const std::string& seq_text : AllSequences()) {
    const EulerSequence seq = *EulerSequence::Parse(seq_text);
    for (const Sample& s : samples) {
      const Rotation R = *Rotation::FromMatrix(s.R);
      const EulerAngles e = R.ToEuler(seq);
      const std::string where = seq_text + " " + s.label;
      EXPECT_EQ(e.sequence, seq);
      ExpectCanonicalEuler(e, seq_text, where);
      // Rebuilt independently, and through the library.
      EXPECT_LE(Track(AngleBetween(s.R, ExpectedEuler(seq_text, e.angles_rad))), kTol) << where;
      const Rotation back = *Rotation::FromEuler(seq, e.angles_rad);
      ExpectUnitCanonical(back, where);
      EXPECT_LE(Track(AngleBetween(s.R, back.ToMatrix())), kTol) << where;
    }
  }
  std::cout << "max error Euler x24: " << g_max_error << " rad\n";
}

TEST(RotationPropertyTest, FromEulerMatchesElementaryProducts) {
  g_max_error = 0;
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> angle(-4, 4);  // beyond ±π on purpose
  for (const std::string& seq : AllSequences()) {
    for (int n = 0; n < 100; ++n) {
      const Eigen::Vector3d a(angle(rng), angle(rng), angle(rng));
      const Rotation R = *Rotation::FromEuler(seq, a);
      ExpectUnitCanonical(R, seq);
      EXPECT_LE(Track(AngleBetween(ExpectedEuler(seq, a), R.ToMatrix())), kTol) << seq;
    }
  }
  std::cout << "max error FromEuler: " << g_max_error << " rad\n";
}

TEST(RotationPropertyTest, GimbalLockAllSequences) {
  g_max_error = 0;
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (const std::string& seq : AllSequences()) {
    const std::vector<double> locks = IsProper(seq) ? std::vector<double>{0, kPi} : std::vector<double>{kPi / 2, -kPi / 2};
    for (const double lock : locks) {
      for (const double offset : {0.0, 1e-10, -1e-10, 1e-8, -1e-8, 1e-12, -1e-12, 5e-14, -5e-14}) {
        for (int n = 0; n < 10; ++n) {
          const Eigen::Vector3d a(angle(rng), lock + offset, angle(rng));
          const Eigen::Matrix3d expected = ExpectedEuler(seq, a);
          const Rotation R = *Rotation::FromEuler(seq, a);
          std::ostringstream where;
          where << seq << " lock " << lock << " offset " << offset;
          EXPECT_LE(Track(AngleBetween(expected, R.ToMatrix())), kTol) << where.str();
          const EulerAngles e = R.ToEuler(*EulerSequence::Parse(seq));
          ExpectCanonicalEuler(e, seq, where.str());
          EXPECT_LE(Track(AngleBetween(expected, ExpectedEuler(seq, e.angles_rad))), kTol) << where.str();
          if (std::abs(offset) < 1e-13) {
            // Inside kGimbalLockToleranceRad: folded, and the fold costs at most ~the offset.
            EXPECT_TRUE(e.gimbal_lock) << where.str();
            EXPECT_EQ(e.angles_rad[2], 0.0) << where.str();
            // The middle angle is reported at the singular value itself.
            const double canonical_lock = IsProper(seq) ? (std::abs(lock) < 1 ? 0.0 : kPi) : lock;
            EXPECT_EQ(e.angles_rad[1], canonical_lock) << where.str();
          } else if (std::abs(offset) >= 1e-10) {
            EXPECT_FALSE(e.gimbal_lock) << where.str();  // tolerance is kGimbalLockToleranceRad = 1e-13
          }
        }
      }
    }
  }
  std::cout << "max error at/near gimbal lock: " << g_max_error << " rad\n";
}

TEST(RotationPropertyTest, RollPitchYawRoundTrip) {
  g_max_error = 0;
  for (const Sample& s : Samples()) {
    const Rotation R = *Rotation::FromMatrix(s.R);
    const RollPitchYaw rpy = R.ToRollPitchYaw();
    EXPECT_LE(std::abs(rpy.roll_rad), kPi);
    EXPECT_LE(std::abs(rpy.yaw_rad), kPi);
    EXPECT_LE(std::abs(rpy.pitch_rad), kPi / 2);
    if (rpy.gimbal_lock) {
      EXPECT_EQ(rpy.roll_rad, 0.0);
    }
    EXPECT_LE(Track(AngleBetween(s.R, Rz(rpy.yaw_rad) * Ry(rpy.pitch_rad) * Rx(rpy.roll_rad))), kTol) << s.label;
    const Rotation back = *Rotation::FromRollPitchYaw(rpy.roll_rad, rpy.pitch_rad, rpy.yaw_rad);
    EXPECT_LE(Track(AngleBetween(s.R, back.ToMatrix())), kTol) << s.label;
    // Same numbers as intrinsic ZYX by (yaw, pitch, roll).
    const EulerAngles zyx = R.ToEuler(*EulerSequence::Parse("ZYX"));
    EXPECT_EQ(zyx.angles_rad[0], rpy.yaw_rad);
    EXPECT_EQ(zyx.angles_rad[1], rpy.pitch_rad);
    EXPECT_EQ(zyx.angles_rad[2], rpy.roll_rad);
    EXPECT_EQ(zyx.gimbal_lock, rpy.gimbal_lock);
  }
  // Exact lock: pitch +90°, only yaw − roll is defined; roll is reported 0.
  const RollPitchYaw locked = Rotation::FromRollPitchYaw(0.3, kPi / 2, 1.0)->ToRollPitchYaw();
  EXPECT_TRUE(locked.gimbal_lock);
  EXPECT_EQ(locked.roll_rad, 0.0);
  EXPECT_NEAR(locked.yaw_rad, 0.7, 1e-12);
  const RollPitchYaw locked_down = Rotation::FromRollPitchYaw(0.3, -kPi / 2, 1.0)->ToRollPitchYaw();
  EXPECT_TRUE(locked_down.gimbal_lock);
  EXPECT_NEAR(locked_down.yaw_rad, 1.3, 1e-12);
  std::cout << "max error roll-pitch-yaw: " << g_max_error << " rad\n";
}

TEST(RotationPropertyTest, AxisAngleAndRotationVectorRoundTrip) {
  g_max_error = 0;
  for (const Sample& s : Samples()) {
    const Rotation R = *Rotation::FromMatrix(s.R);
    const AxisAngle aa = R.ToAxisAngle();
    EXPECT_GE(aa.angle_rad, 0.0);
    EXPECT_LE(aa.angle_rad, kPi);
    EXPECT_NEAR(aa.axis.norm(), 1.0, 1e-15) << s.label;
    EXPECT_LE(Track(AngleBetween(s.R, ExpectedAxisAngle(aa.axis, aa.angle_rad))), kTol) << s.label;
    EXPECT_LE(Track(AngleBetween(s.R, Rotation::FromAxisAngle(aa.axis, aa.angle_rad)->ToMatrix())), kTol);

    const Eigen::Vector3d rv = R.ToRotationVector();
    EXPECT_LE(rv.norm(), kPi + 1e-15);
    const double theta = rv.norm();
    const Eigen::Matrix3d from_rv = theta > 0 ? ExpectedAxisAngle(rv / theta, theta) : Eigen::Matrix3d::Identity();
    EXPECT_LE(Track(AngleBetween(s.R, from_rv)), kTol) << s.label;
    const Rotation back = *Rotation::FromRotationVector(rv);
    ExpectUnitCanonical(back, s.label);
    EXPECT_LE(Track(AngleBetween(s.R, back.ToMatrix())), kTol) << s.label;
    // The angle agrees with the independent metric.
    EXPECT_NEAR(aa.angle_rad, AngleBetween(Eigen::Matrix3d::Identity(), s.R), kTol) << s.label;
  }
  std::cout << "max error axis-angle/rotation vector: " << g_max_error << " rad\n";
}

TEST(RotationPropertyTest, AxisAngleInputForms) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-10, 10);
  for (int n = 0; n < 200; ++n) {
    const Eigen::Vector3d axis = RandomUnitVector(rng) * (n % 2 == 0 ? 3.7 : 1e-6);  // any length ≥ 1e-12
    const double a = angle(rng);
    const Rotation R = *Rotation::FromAxisAngle(axis, a);
    ExpectUnitCanonical(R, "axis-angle");
    EXPECT_LE(AngleBetween(ExpectedAxisAngle(axis, a), R.ToMatrix()), kTol);
    const Rotation V = *Rotation::FromRotationVector(a * axis.normalized());
    EXPECT_LE(AngleBetween(ExpectedAxisAngle(axis, a), V.ToMatrix()), kTol);
  }
  // Identity conventions.
  const AxisAngle id = Rotation().ToAxisAngle();
  EXPECT_EQ(id.angle_rad, 0.0);
  EXPECT_EQ(id.axis, Eigen::Vector3d::UnitX());
  EXPECT_EQ(Rotation().ToRotationVector(), Eigen::Vector3d::Zero());
  const Rotation zero = *Rotation::FromRotationVector(Eigen::Vector3d::Zero());
  EXPECT_EQ(zero.quaternion().w(), 1.0);
  EXPECT_EQ(zero.quaternion().vec(), Eigen::Vector3d::Zero());
  // Tiny rotation vectors survive exactly (no division by ~0).
  const Eigen::Vector3d tiny(1e-300, -2e-300, 3e-300);
  EXPECT_LE((Rotation::FromRotationVector(tiny)->ToRotationVector() - tiny).norm(), 1e-310);
  const Eigen::Vector3d small(1e-9, -2e-9, 3e-9);
  EXPECT_LE((Rotation::FromRotationVector(small)->ToRotationVector() - small).norm(), 1e-24);
}

TEST(RotationPropertyTest, AllPairsThroughEveryForm) {
  // quaternion → matrix → Euler(each) → rpy → axis-angle → rotation vector → quaternion.
  g_max_error = 0;
  for (const Sample& s : Samples()) {
    Rotation R = *Rotation::FromMatrix(s.R);
    for (const std::string& seq : AllSequences()) {
      R = *Rotation::FromEuler(seq, R.ToEuler(*EulerSequence::Parse(seq)).angles_rad);
    }
    const RollPitchYaw rpy = R.ToRollPitchYaw();
    R = *Rotation::FromRollPitchYaw(rpy.roll_rad, rpy.pitch_rad, rpy.yaw_rad);
    const AxisAngle aa = R.ToAxisAngle();
    R = *Rotation::FromAxisAngle(aa.axis, aa.angle_rad);
    R = *Rotation::FromRotationVector(R.ToRotationVector());
    R = *Rotation::FromMatrix(R.ToMatrix());
    const Eigen::Quaterniond q = R.quaternion();
    R = *Rotation::FromQuaternion(q.w(), q.x(), q.y(), q.z());
    ExpectUnitCanonical(R, s.label);
    // 30 conversions in a row: allow their rounding to add up, still far below 1e-12.
    EXPECT_LE(Track(AngleBetween(s.R, R.ToMatrix())), kTol) << s.label;
  }
  std::cout << "max error after a chain of 30 conversions: " << g_max_error << " rad\n";
}

TEST(RotationPropertyTest, HomogeneousRoundTrip) {
  g_max_error = 0;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> coord(-100, 100);
  for (const Sample& s : Samples()) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = s.R;
    M.topRightCorner<3, 1>() = Eigen::Vector3d(coord(rng), coord(rng), coord(rng));
    const Result<RigidTransform> X = RigidTransform::FromMatrix4(M);
    ASSERT_TRUE(X.ok()) << s.label << ": " << X.error().message;
    const Eigen::Matrix4d back = X->ToMatrix4();
    EXPECT_LE(Track(AngleBetween(s.R, back.topLeftCorner<3, 3>())), kTol) << s.label;
    EXPECT_LE(OrthonormalityError(back.topLeftCorner<3, 3>()), kTol) << s.label;
    EXPECT_EQ(Eigen::Vector3d(back.topRightCorner<3, 1>()), Eigen::Vector3d(M.topRightCorner<3, 1>()));
    EXPECT_EQ(back.row(3), Eigen::RowVector4d(0, 0, 0, 1));
  }
  std::cout << "max error homogeneous 4x4: " << g_max_error << " rad\n";
}

// ---------------------------------------------------------------------------------------------
// Algebra

TEST(RotationTest, CompositionInverseAndAngleTo) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(0, kPi);
  for (int n = 0; n < 100; ++n) {
    const Eigen::Matrix3d A = ExpectedAxisAngle(RandomUnitVector(rng), angle(rng));
    const Eigen::Matrix3d B = ExpectedAxisAngle(RandomUnitVector(rng), angle(rng));
    const Rotation R_WA = *Rotation::FromMatrix(A);
    const Rotation R_AB = *Rotation::FromMatrix(B);
    const Rotation R_WB = R_WA * R_AB;
    ExpectUnitCanonical(R_WB, "product");
    EXPECT_LE(AngleBetween(A * B, R_WB.ToMatrix()), kTol);
    EXPECT_LE(AngleBetween(A.transpose(), R_WA.inverse().ToMatrix()), kTol);
    EXPECT_LE((R_WA * R_WA.inverse()).AngleTo(Rotation()), kTol);
    const Eigen::Vector3d v = RandomUnitVector(rng);
    EXPECT_LE((R_WA * v - A * v).norm(), 1e-15);
    EXPECT_NEAR(R_WA.AngleTo(R_WB), AngleBetween(A, A * B), kTol);
    EXPECT_NEAR(R_WA.AngleTo(R_WB), R_WB.AngleTo(R_WA), kTol);
  }
  // AngleTo is accurate at both ends.
  const Rotation tiny = *Rotation::FromAxisAngle(Eigen::Vector3d(1, 2, 3), 1e-14);
  EXPECT_NEAR(Rotation().AngleTo(tiny), 1e-14, 1e-28);
  const Rotation half = *Rotation::FromAxisAngle(Eigen::Vector3d(1, 2, 3), kPi - 1e-9);
  EXPECT_NEAR(Rotation().AngleTo(half), kPi - 1e-9, 1e-15);
  EXPECT_NEAR(Rotation().AngleTo(*Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), kPi)), kPi, 1e-15);
}

TEST(RotationTest, MakeUncheckedCanonicalisesSign) {
  const Rotation R = Rotation::MakeUnchecked(Eigen::Quaterniond(-0.5, 0.5, -0.5, 0.5));
  EXPECT_EQ(R.quaternion().w(), 0.5);
  EXPECT_EQ(R.quaternion().x(), -0.5);
  EXPECT_EQ(R.quaternion().y(), 0.5);
  EXPECT_EQ(R.quaternion().z(), -0.5);
}

// ---------------------------------------------------------------------------------------------
// Slerp

TEST(RotationSlerpTest, EndpointsMidpointAndConstantSpeed) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(0, kPi);
  for (int n = 0; n < 200; ++n) {
    const double scale = n < 50 ? 1.0 : n < 100 ? 1e-9 : n < 150 ? 1e-14 : 1.0;
    const Rotation a = *Rotation::FromAxisAngle(RandomUnitVector(rng), angle(rng));
    const Rotation rel = *Rotation::FromAxisAngle(RandomUnitVector(rng), scale * angle(rng) * (n >= 150 ? 0.999 : 1.0));
    const Rotation b = a * rel;
    const double total = a.AngleTo(b);
    EXPECT_LE(Rotation::Slerp(a, b, 0).AngleTo(a), 1e-15);
    EXPECT_LE(Rotation::Slerp(a, b, 1).AngleTo(b), 1e-15);
    for (const double t : {0.1, 0.25, 0.5, 0.9}) {
      const Rotation s = Rotation::Slerp(a, b, t);
      ExpectUnitCanonical(s, "slerp");
      EXPECT_NEAR(a.AngleTo(s), t * total, kTol) << n;
      EXPECT_NEAR(s.AngleTo(b), (1 - t) * total, kTol) << n;
      // On the geodesic: the relative rotation is a power of a⁻¹b with the same axis.
      const Eigen::Vector3d expected_rv = t * (a.inverse() * b).ToRotationVector();
      EXPECT_LE((a.inverse() * s).AngleTo(*Rotation::FromRotationVector(expected_rv)), kTol) << n;
    }
  }
}

TEST(RotationSlerpTest, AccurateAcrossScalesIncludingTheLerpSwitch) {
  // Relative angles from 1e-16 to π − 1e-9, through the switch to normalised lerp at ~2e-6 rad.
  std::mt19937_64 rng(77);
  std::vector<double> angles;
  for (double e = -16; e <= 0.4; e += 0.25) angles.push_back(std::pow(10.0, e));
  for (const double a : {1.9e-6, 2e-6, 2.1e-6, kPi - 1e-9, kPi - 1e-6}) angles.push_back(a);
  for (const double total : angles) {
    const Rotation a = *Rotation::FromAxisAngle(RandomUnitVector(rng), 2.0);
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    const Rotation b = a * *Rotation::FromAxisAngle(axis, total);
    for (const double t : {0.001, 0.3, 0.5, 0.999}) {
      const Rotation s = Rotation::Slerp(a, b, t);
      EXPECT_NEAR(s.quaternion().norm(), 1.0, 1e-15) << total;
      const Rotation expected = a * *Rotation::FromAxisAngle(axis, t * total);
      EXPECT_LE(s.AngleTo(expected), kTol) << "total " << total << " t " << t;
    }
  }
}

TEST(RotationSlerpTest, TakesTheShortPath) {
  // 350° apart one way is 10° the other.
  const Rotation a = *Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), 0.0);
  const Rotation b = *Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), -10 * kPi / 180);
  const Rotation b_long = *Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), 350 * kPi / 180);
  EXPECT_LE(b.AngleTo(b_long), kTol);
  const Rotation mid = Rotation::Slerp(a, b_long, 0.5);
  EXPECT_LE(mid.AngleTo(*Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), -5 * kPi / 180)), kTol);
  // Sign of the stored quaternions does not matter.
  const Rotation c = *Rotation::FromAxisAngle(Eigen::Vector3d(1, 1, 0), 3.0);
  const Rotation d = *Rotation::FromAxisAngle(Eigen::Vector3d(0, 1, 1), -3.0);
  EXPECT_LE(Rotation::Slerp(c, d, 0.5).AngleTo(c), 0.5 * c.AngleTo(d) + kTol);
}

TEST(RotationSlerpTest, ExactlyHalfTurnApartFollowsStoredSign) {
  // q_a = (1,0,0,0), q_b = (0,0,0,1): ⟨q_a, q_b⟩ = 0, no flip, so the path turns about +z.
  const Rotation a;
  const Rotation b = *Rotation::FromQuaternion(0, 0, 0, 1);
  const Rotation mid = Rotation::Slerp(a, b, 0.5);
  EXPECT_LE(mid.AngleTo(*Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), kPi / 2)), kTol);
}

// ---------------------------------------------------------------------------------------------
// Validation

TEST(RotationValidationTest, Quaternion) {
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  {
    const Result<Rotation> r = Rotation::FromQuaternion(nan, 0, 0, 1);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("non-finite value in quaternion (w=nan"), std::string::npos) << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromQuaternion(1, inf, 0, 0);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("x=inf"), std::string::npos) << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromQuaternion(3.2e-14, 0, 0, 0);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("quaternion norm 3.2e-14 is below 1e-12; cannot normalise"), std::string::npos)
        << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromQuaternion(0, 0, 0, 0);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("norm 0 is below"), std::string::npos) << r.error().message;
  }
  // Non-unit quaternions are normalised, however large or small.
  for (const double scale : {1e-11, 2.0, 1e200}) {
    const Result<Rotation> r = Rotation::FromQuaternion(scale, scale, 0, 0);
    ASSERT_TRUE(r.ok()) << scale;
    ExpectUnitCanonical(*r, "scaled");
    EXPECT_LE(AngleBetween(Rx(kPi / 2), r->ToMatrix()), kTol);
  }
  // (1,1,0,0) is a 90° turn about x, not Eigen's det-5 matrix.
  EXPECT_NEAR(Rotation::FromQuaternion(1, 1, 0, 0)->ToMatrix().determinant(), 1.0, 1e-15);
}

TEST(RotationValidationTest, Matrix) {
  {
    Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
    M(1, 2) = std::nan("");
    const Result<Rotation> r = Rotation::FromMatrix(M);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("non-finite value in rotation matrix: R(1, 2) = nan"), std::string::npos)
        << r.error().message;
  }
  {
    Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
    M(0, 0) = 1.015;  // (RᵀR)₀₀ = 1.030225
    const Result<Rotation> r = Rotation::FromMatrix(M);
    ASSERT_FALSE(r.ok());
    // The exact computed value, in full (format.h: shortest round-trip, so a value just over the
    // tolerance never reads as equal to it).
    EXPECT_NE(r.error().message.find("matrix is not orthonormal: max |RᵀR − I| = 0.0302249999999"), std::string::npos)
        << r.error().message;
    EXPECT_NE(r.error().message.find(" exceeds 1e-06"), std::string::npos) << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromMatrix(Eigen::Matrix3d::Zero());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("= 1 exceeds"), std::string::npos) << r.error().message;
  }
  {
    const Eigen::Matrix3d reflection = Eigen::Vector3d(1, 1, -1).asDiagonal();
    const Result<Rotation> r = Rotation::FromMatrix(reflection * Rz(0.3));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("det = -1"), std::string::npos) << r.error().message;
  }
  // Near-rotations (within 1e-6) are accepted and come out orthonormal.
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> noise(-2e-7, 2e-7);
  for (int n = 0; n < 50; ++n) {
    const Eigen::Matrix3d R = ExpectedAxisAngle(RandomUnitVector(rng), 0.06 * n);
    Eigen::Matrix3d M = R;
    for (int k = 0; k < 9; ++k) M(k / 3, k % 3) += noise(rng);
    const Result<Rotation> r = Rotation::FromMatrix(M);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ExpectUnitCanonical(*r, "near-rotation");
    EXPECT_LE(AngleBetween(R, r->ToMatrix()), 2e-6);
  }
}

TEST(RotationValidationTest, EulerAxisAngleRotationVectorRpy) {
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  {
    const Result<Rotation> r = Rotation::FromEuler("ZYX", Eigen::Vector3d(0, nan, 0));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("non-finite Euler angle in ZYX (0, nan, 0)"), std::string::npos)
        << r.error().message;
  }
  {
    EulerSequence bad;
    bad.axes = {0, 0, 1};
    const Result<Rotation> r = Rotation::FromEuler(bad, Eigen::Vector3d::Zero());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("neighbouring axes must differ"), std::string::npos);
    bad.axes = {0, 5, 1};
    EXPECT_FALSE(Rotation::FromEuler(bad, Eigen::Vector3d::Zero()).ok());
  }
  {
    const Result<Rotation> r = Rotation::FromEuler("XyZ", Eigen::Vector3d::Zero());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("\"XyZ\": mix of upper and lower case"), std::string::npos);
  }
  {
    const Result<Rotation> r = Rotation::FromAxisAngle(Eigen::Vector3d(1e-13, 0, 0), 1.0);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().message.find("rotation axis length 1e-13 is below 1e-12"), std::string::npos)
        << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromAxisAngle(Eigen::Vector3d::Zero(), 1.0);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("length 0 is below"), std::string::npos) << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromAxisAngle(Eigen::Vector3d::UnitX(), inf);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("angle inf"), std::string::npos) << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromRotationVector(Eigen::Vector3d(0, -inf, 0));
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("(0, -inf, 0)"), std::string::npos) << r.error().message;
  }
  {
    const Result<Rotation> r = Rotation::FromRollPitchYaw(0, 0, nan);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("yaw=nan"), std::string::npos) << r.error().message;
  }
  // Any finite angle is fine.
  EXPECT_TRUE(Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), 1e6).ok());
  EXPECT_TRUE(Rotation::FromRotationVector(Eigen::Vector3d(1e200, 0, 0)).ok());
}

// ---------------------------------------------------------------------------------------------
// scipy cross-check

#ifdef FRAMEGRAPH_SCIPY_SCRIPT
TEST(RotationScipyTest, MatchesScipyOnEveryEulerSequence) {
  const std::filesystem::path python = "/usr/bin/python3";
  if (!std::filesystem::exists(python)) GTEST_SKIP() << "/usr/bin/python3 not found";
  if (std::system("/usr/bin/python3 -c 'import scipy.spatial.transform' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "scipy is not importable by /usr/bin/python3";
  }
  const std::filesystem::path dir = ::testing::TempDir();
  const std::string tag = std::to_string(std::random_device{}());
  const std::filesystem::path in_path = dir / ("framegraph_scipy_in_" + tag + ".txt");
  const std::filesystem::path out_path = dir / ("framegraph_scipy_out_" + tag + ".txt");

  // Inputs: random angles and, for every sequence, exact and near gimbal lock.
  struct Line {
    std::string seq;
    Eigen::Vector3d input;
    Eigen::Vector3d ours;  // our ToEuler of our FromEuler(input)
    Rotation R;
  };
  std::vector<Line> lines;
  std::mt19937_64 rng(31337);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (const std::string& seq : AllSequences()) {
    const double lock = IsProper(seq) ? 0 : kPi / 2;
    std::vector<double> middles;
    for (int n = 0; n < 20; ++n) middles.push_back(angle(rng) * (IsProper(seq) ? 1.0 : 0.5));
    for (const double m : {lock, lock + 1e-10, lock - 1e-8, IsProper(seq) ? kPi : -kPi / 2}) middles.push_back(m);
    for (const double m : middles) {
      const Eigen::Vector3d input(angle(rng), m, angle(rng));
      const Rotation R = *Rotation::FromEuler(seq, input);
      lines.push_back({seq, input, R.ToEuler(*EulerSequence::Parse(seq)).angles_rad, R});
    }
  }
  {
    std::ofstream in(in_path);
    in.precision(17);
    for (const Line& l : lines) {
      in << l.seq << ' ' << l.input.x() << ' ' << l.input.y() << ' ' << l.input.z() << ' ' << l.ours.x() << ' '
         << l.ours.y() << ' ' << l.ours.z() << '\n';
    }
  }
  const std::string command = "/usr/bin/python3 '" + std::string(FRAMEGRAPH_SCIPY_SCRIPT) + "' '" + in_path.string() +
                              "' '" + out_path.string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream out(out_path);
  std::string version;
  out >> version;
  std::cout << "scipy " << version << "\n";
  double max_from_euler = 0, max_rebuild = 0, max_quat = 0;
  for (const Line& l : lines) {
    // Per line: 9 entries of from_euler(seq, input), 9 of from_euler(seq, ours), and scipy's
    // quaternion (x, y, z, w) and rotation vector of from_euler(seq, input).
    Eigen::Matrix3d from_input, from_ours;
    for (int k = 0; k < 9; ++k) out >> from_input(k / 3, k % 3);
    for (int k = 0; k < 9; ++k) out >> from_ours(k / 3, k % 3);
    double x, y, z, w;
    out >> x >> y >> z >> w;
    Eigen::Vector3d rotvec;
    out >> rotvec.x() >> rotvec.y() >> rotvec.z();
    ASSERT_TRUE(out.good()) << "short scipy output";
    const double e1 = AngleBetween(from_input, l.R.ToMatrix());
    const double e2 = AngleBetween(from_input, from_ours);
    const double e3 = l.R.AngleTo(*Rotation::FromQuaternion(w, x, y, z));
    // Rotation vectors: same rotation, and the same vector unless at exactly 180° (±u).
    EXPECT_LE(l.R.AngleTo(*Rotation::FromRotationVector(rotvec)), kTol) << l.seq;
    if (rotvec.norm() < kPi - 1e-6) {
      EXPECT_LE((l.R.ToRotationVector() - rotvec).norm(), 1e-14) << l.seq;
    }
    max_from_euler = std::max(max_from_euler, e1);
    max_rebuild = std::max(max_rebuild, e2);
    max_quat = std::max(max_quat, e3);
    EXPECT_LE(e1, kTol) << l.seq << " " << l.input.transpose();
    EXPECT_LE(e2, kTol) << l.seq << " " << l.input.transpose() << " -> " << l.ours.transpose();
    EXPECT_LE(e3, kTol) << l.seq;
  }
  std::cout << "vs scipy: from_euler " << max_from_euler << ", rebuild of our angles " << max_rebuild
            << ", quaternion " << max_quat << " rad over " << lines.size() << " cases\n";
  std::filesystem::remove(in_path);
  std::filesystem::remove(out_path);
}
#endif

}  // namespace
}  // namespace framegraph::core
