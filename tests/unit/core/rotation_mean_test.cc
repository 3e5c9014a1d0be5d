// core::WeightedMean: scipy's weighted chordal L2 mean (python/tests/test_local.py checks it
// against scipy itself on random cases; these are the cases whose answer is known exactly).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "framegraph/core/rotation.h"

namespace framegraph::core {
namespace {

constexpr double kPi = std::numbers::pi;

Rotation AboutZ(double angle) { return *Rotation::FromAxisAngle(Eigen::Vector3d::UnitZ(), angle); }

TEST(WeightedMeanTest, SymmetricPairAveragesToTheMiddle) {
  const std::vector<Rotation> r = {AboutZ(0.3), AboutZ(-0.3)};
  const Result<Rotation> mean = WeightedMean(r);
  ASSERT_TRUE(mean.ok()) << mean.error().message;
  EXPECT_LT(mean->AngleTo(Rotation()), 1e-15);
  // Both orientations given with the other quaternion sign: the same mean (q and -q are one rotation).
  const Eigen::Quaterniond q = AboutZ(-0.3).quaternion();
  const std::vector<Rotation> flipped = {AboutZ(0.3), *Rotation::FromQuaternion(-q.w(), -q.x(), -q.y(), -q.z())};
  EXPECT_LT(WeightedMean(flipped)->AngleTo(Rotation()), 1e-15);
}

TEST(WeightedMeanTest, WeightsPullTowardsTheHeavierRotation) {
  // For rotations about one axis the chordal mean of angles ±a with weights w1, w2 is the angle
  // φ with tan(φ) = (w1 − w2) sin(a) / ((w1 + w2) cos(a)) (half-angle quaternions: φ/2 from a/2).
  const double a = 0.8;
  const std::vector<Rotation> r = {AboutZ(a), AboutZ(-a)};
  const std::vector<double> w = {3.0, 1.0};
  const Result<Rotation> mean = WeightedMean(r, w);
  ASSERT_TRUE(mean.ok());
  // K = Σ w q qᵀ in the (w, z) plane: [[4c², 2cs], [2cs, 4s²]] with c = cos(a/2), s = sin(a/2).
  const double c = std::cos(a / 2), s = std::sin(a / 2);
  const double half = 0.5 * std::atan2(2 * 2 * c * s, 4 * c * c - 4 * s * s);
  EXPECT_LT(mean->AngleTo(AboutZ(2 * half)), 1e-14);
  EXPECT_GT(2 * half, 0.0);
  EXPECT_LT(2 * half, a);
  // A zero weight drops a rotation.
  const std::vector<double> only_first = {1.0, 0.0};
  EXPECT_LT(WeightedMean(r, only_first)->AngleTo(AboutZ(a)), 1e-15);
}

TEST(WeightedMeanTest, RefusesBadInputNamingTheField) {
  const std::vector<Rotation> two = {AboutZ(0.1), AboutZ(kPi / 2)};
  EXPECT_EQ(WeightedMean(std::vector<Rotation>{}).error().message,
            "field \"rotations\" must hold at least one rotation, got none");
  const std::vector<double> negative = {1.0, -2.0};
  EXPECT_EQ(WeightedMean(two, negative).error().message, "field \"weights[1]\" must not be negative, got -2");
  const std::vector<double> zeros = {0.0, 0.0};
  EXPECT_EQ(WeightedMean(two, zeros).error().message, "field \"weights\" must not be all zero");
  const std::vector<double> nan = {std::numeric_limits<double>::quiet_NaN(), 1.0};
  EXPECT_EQ(WeightedMean(two, nan).error().message, "field \"weights[0]\" must be finite, got nan");
  const std::vector<double> short_list = {1.0};
  EXPECT_EQ(WeightedMean(two, short_list).error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(WeightedMean(two, short_list).error().message.find("one weight per rotation"), std::string::npos);
}

}  // namespace
}  // namespace framegraph::core
