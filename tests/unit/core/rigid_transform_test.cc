#include "framegraph/core/rigid_transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "framegraph/core/result.h"
#include "framegraph/core/rotation.h"

namespace framegraph::core {
namespace {

// Frames: W world, A, B, C arbitrary.

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

Eigen::Vector3d RandomUnitVector(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  } while (v.norm() < 1e-3);
  return v.normalized();
}

RigidTransform RandomTransform(std::mt19937_64& rng, double angle_scale = 1.0) {
  std::uniform_real_distribution<double> angle(0, kPi);
  std::uniform_real_distribution<double> coord(-10, 10);
  const Rotation R = *Rotation::FromAxisAngle(RandomUnitVector(rng), angle_scale * angle(rng));
  return RigidTransform(R, Eigen::Vector3d(coord(rng), coord(rng), coord(rng)));
}

/// Rotation angle plus translation distance (m) between two transforms.
double Distance(const RigidTransform& a, const RigidTransform& b) {
  return a.rotation().AngleTo(b.rotation()) + (a.translation() - b.translation()).norm();
}

TEST(RigidTransformTest, IdentityByDefault) {
  const RigidTransform X;
  EXPECT_EQ(X.ToMatrix4(), Eigen::Matrix4d::Identity());
  EXPECT_EQ(X * Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 2, 3));
}

TEST(RigidTransformTest, Tf2PointVersusVector) {
  // 180° about x, translation (10, 20, 30).
  const RigidTransform X_AB(*Rotation::FromAxisAngle(Eigen::Vector3d::UnitX(), kPi), Eigen::Vector3d(10, 20, 30));
  const Eigen::Vector3d p_AQ = X_AB * Eigen::Vector3d(1, 2, 3);
  EXPECT_LE((p_AQ - Eigen::Vector3d(11, 18, 27)).norm(), 1e-14);
  const Eigen::Vector3d v_A = X_AB.ApplyToVector(Eigen::Vector3d(1, 2, 3));
  EXPECT_LE((v_A - Eigen::Vector3d(1, -2, -3)).norm(), 1e-14);
}

TEST(RigidTransformTest, CompositionMatchesHomogeneousProduct) {
  std::mt19937_64 rng(17);
  for (int n = 0; n < 200; ++n) {
    const RigidTransform X_AB = RandomTransform(rng);
    const RigidTransform X_BC = RandomTransform(rng);
    const RigidTransform X_AC = X_AB * X_BC;
    const Eigen::Matrix4d expected = X_AB.ToMatrix4() * X_BC.ToMatrix4();
    EXPECT_LE((X_AC.ToMatrix4() - expected).cwiseAbs().maxCoeff(), 1e-13);
    // Points map consistently through either path.
    const Eigen::Vector3d p_CQ(1.5, -2, 0.25);
    EXPECT_LE((X_AC * p_CQ - X_AB * (X_BC * p_CQ)).norm(), 1e-13);
    // Associativity.
    const RigidTransform X_CD = RandomTransform(rng);
    EXPECT_LE(Distance((X_AB * X_BC) * X_CD, X_AB * (X_BC * X_CD)), 1e-13);
  }
}

TEST(RigidTransformTest, InverseCancels) {
  std::mt19937_64 rng(23);
  for (int n = 0; n < 200; ++n) {
    const RigidTransform X_AB = RandomTransform(rng, n % 4 == 0 ? 1e-9 : 1.0);
    const RigidTransform X_BA = X_AB.inverse();
    EXPECT_LE(Distance(X_AB * X_BA, RigidTransform()), 1e-13);
    EXPECT_LE(Distance(X_BA * X_AB, RigidTransform()), 1e-13);
    EXPECT_LE((X_BA.ToMatrix4() - X_AB.ToMatrix4().inverse()).cwiseAbs().maxCoeff(), 1e-13);
    const Eigen::Vector3d p_BQ(3, -1, 2);
    EXPECT_LE((X_BA * (X_AB * p_BQ) - p_BQ).norm(), 1e-13);
  }
}

TEST(RigidTransformTest, Matrix4RoundTrip) {
  std::mt19937_64 rng(29);
  for (int n = 0; n < 200; ++n) {
    const RigidTransform X = RandomTransform(rng, n % 3 == 0 ? 1.0 : n % 3 == 1 ? 1e-14 : 0.999999);
    const Eigen::Matrix4d M = X.ToMatrix4();
    EXPECT_EQ(M.row(3), Eigen::RowVector4d(0, 0, 0, 1));
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    EXPECT_LE((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), kTol);
    EXPECT_NEAR(R.determinant(), 1.0, kTol);
    const Result<RigidTransform> back = RigidTransform::FromMatrix4(M);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_LE(back->rotation().AngleTo(X.rotation()), kTol);
    EXPECT_EQ(back->translation(), X.translation());
  }
  // Half turn about a coordinate axis survives (trace-only formulas fail here).
  Eigen::Matrix4d half = Eigen::Matrix4d::Identity();
  half(1, 1) = -1;
  half(2, 2) = -1;
  half(0, 3) = 5;
  const Result<RigidTransform> X = RigidTransform::FromMatrix4(half);
  ASSERT_TRUE(X.ok());
  EXPECT_LE(X->rotation().AngleTo(*Rotation::FromAxisAngle(Eigen::Vector3d::UnitX(), kPi)), kTol);
}

TEST(RigidTransformTest, Matrix4Validation) {
  {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M(3, 0) = 0.5;
    const Result<RigidTransform> X = RigidTransform::FromMatrix4(M);
    ASSERT_FALSE(X.ok());
    EXPECT_EQ(X.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(X.error().message.find("bottom row of homogeneous transform is (0.5, 0, 0, 1)"), std::string::npos)
        << X.error().message;
    EXPECT_NE(X.error().message.find("off (0, 0, 0, 1) by 0.5"), std::string::npos) << X.error().message;
  }
  {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M(3, 3) = 2;
    const Result<RigidTransform> X = RigidTransform::FromMatrix4(M);
    ASSERT_FALSE(X.ok());
    EXPECT_NE(X.error().message.find("by 1 >"), std::string::npos) << X.error().message;
  }
  {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M(3, 2) = 1e-10;  // within 1e-9: accepted
    EXPECT_TRUE(RigidTransform::FromMatrix4(M).ok());
  }
  {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M(1, 3) = std::numeric_limits<double>::infinity();
    const Result<RigidTransform> X = RigidTransform::FromMatrix4(M);
    ASSERT_FALSE(X.ok());
    EXPECT_EQ(X.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(X.error().message.find("non-finite value in homogeneous 4x4 transform: X(1, 3) = inf"),
              std::string::npos)
        << X.error().message;
  }
  {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M(2, 2) = -1;  // reflection
    const Result<RigidTransform> X = RigidTransform::FromMatrix4(M);
    ASSERT_FALSE(X.ok());
    EXPECT_NE(X.error().message.find("det = -1"), std::string::npos) << X.error().message;
  }
  {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M(0, 1) = 0.1;
    const Result<RigidTransform> X = RigidTransform::FromMatrix4(M);
    ASSERT_FALSE(X.ok());
    EXPECT_NE(X.error().message.find("not orthonormal: max |RᵀR − I| = 0.1"), std::string::npos)
        << X.error().message;
  }
}

TEST(RigidTransformTest, MakeValidatesTranslation) {
  const Result<RigidTransform> bad =
      RigidTransform::Make(Rotation(), Eigen::Vector3d(1, std::nan(""), 0));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(bad.error().message.find("non-finite value in translation (1, nan, 0)"), std::string::npos)
      << bad.error().message;
  const Result<RigidTransform> good = RigidTransform::Make(Rotation(), Eigen::Vector3d(1, 2, 3));
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(good->translation(), Eigen::Vector3d(1, 2, 3));
}

TEST(RigidTransformTest, InterpolationTf2Example) {
  // Identity at 0, translation (2, 4, −6) with yaw 90° at 1: at 0.5, t = (1, 2, −3), yaw 45°.
  const RigidTransform a;
  const RigidTransform b(*Rotation::FromRollPitchYaw(0, 0, kPi / 2), Eigen::Vector3d(2, 4, -6));
  const RigidTransform mid = RigidTransform::Interpolate(a, b, 0.5);
  EXPECT_LE((mid.translation() - Eigen::Vector3d(1, 2, -3)).norm(), 1e-15);
  const Eigen::Quaterniond& q = mid.rotation().quaternion();
  EXPECT_NEAR(q.w(), 0.923880, 1e-6);
  EXPECT_NEAR(q.z(), 0.382683, 1e-6);
  EXPECT_NEAR(q.x(), 0.0, 1e-15);
  EXPECT_NEAR(q.y(), 0.0, 1e-15);
  EXPECT_LE(mid.rotation().AngleTo(*Rotation::FromRollPitchYaw(0, 0, kPi / 4)), kTol);
}

TEST(RigidTransformTest, InterpolationEndpoints) {
  std::mt19937_64 rng(31);
  for (int n = 0; n < 100; ++n) {
    const RigidTransform a = RandomTransform(rng);
    const RigidTransform b = RandomTransform(rng);
    EXPECT_LE(Distance(RigidTransform::Interpolate(a, b, 0), a), 1e-14);
    EXPECT_LE(Distance(RigidTransform::Interpolate(a, b, 1), b), 1e-13);
    const RigidTransform mid = RigidTransform::Interpolate(a, b, 0.5);
    EXPECT_LE((mid.translation() - 0.5 * (a.translation() + b.translation())).norm(), 1e-14);
    EXPECT_NEAR(mid.rotation().AngleTo(a.rotation()), mid.rotation().AngleTo(b.rotation()), kTol);
  }
}

}  // namespace
}  // namespace framegraph::core
