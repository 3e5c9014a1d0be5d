// core::Execute's rotation and pose algebra (compose, inverse, apply, slerp, angle, mean,
// interpolate): properties over identity, tiny and seeded-random rotations (Sophus style), the
// output path shared with convert, and every refusal naming its field. scipy agreement is checked
// end to end by tests/integration/cli/algebra_crosscheck.py.
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/core/requests.h"

namespace framegraph::core {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;

Reply RunOne(const Request& request) {
  FrameGraph graph;
  return Execute(graph, request);
}

template <typename T>
T Ok(const Request& request) {
  const Reply reply = RunOne(request);
  EXPECT_TRUE(std::holds_alternative<T>(reply)) << (IsError(reply) ? std::get<Error>(reply).message : "other reply");
  return std::holds_alternative<T>(reply) ? std::get<T>(reply) : T{};
}

std::string Refusal(const Request& request) {
  const Reply reply = RunOne(request);
  EXPECT_TRUE(IsError(reply));
  if (!IsError(reply)) return "";
  EXPECT_EQ(std::get<Error>(reply).code, ErrorCode::kInvalidArgument);
  return std::get<Error>(reply).message;
}

RotationRep Q(const Rotation& R) {
  const Eigen::Quaterniond& q = R.quaternion();
  return QuaternionRep{{q.w(), q.x(), q.y(), q.z()}};
}

Rotation Back(const RotationRep& rep) {
  Result<Rotation> R = ToRotation(rep);
  EXPECT_TRUE(R.ok());
  return R.ok() ? *R : Rotation();
}

// Identity, tiny, and seeded random rotations.
std::vector<Rotation> Samples() {
  std::vector<Rotation> out = {Rotation(), *Rotation::FromRotationVector({1e-9, -2e-9, 3e-10}),
                               *Rotation::FromAxisAngle({0, 0, 1}, kPi)};
  std::mt19937_64 rng(16);
  std::normal_distribution<double> n;
  for (int i = 0; i < 20; ++i) out.push_back(*Rotation::FromQuaternion(n(rng), n(rng), n(rng), n(rng)));
  return out;
}

TEST(AlgebraTest, ComposeOfRotationAndItsInverseIsIdentity) {
  for (const Rotation& R : Samples()) {
    const Rotation Ri = Back(Ok<ConvertReply>(InverseRequest{Q(R), {}}).result);
    const Rotation I = Back(Ok<ConvertReply>(ComposeRequest{{Q(R), Q(Ri)}, {}}).result);
    EXPECT_LT(I.AngleTo(Rotation()), 1e-15);
  }
}

TEST(AlgebraTest, ComposeIsLeftToRightAndEveryOutputKindIsConvertsOutput) {
  const Rotation A = *Rotation::FromRollPitchYaw(0.1, 0.2, 0.3);
  const Rotation B = *Rotation::FromRollPitchYaw(-0.4, 0.5, 2.0);
  for (RotationKind kind : {RotationKind::kQuaternion, RotationKind::kMatrix, RotationKind::kEuler, RotationKind::kRpy,
                            RotationKind::kAxisAngle, RotationKind::kRotationVector}) {
    const RepOutput out{kind, kind == RotationKind::kEuler ? "zxz" : "", true};
    const ConvertReply got = Ok<ConvertReply>(ComposeRequest{{Q(A), MatrixRep{}, Q(B)}, out});
    EXPECT_EQ(KindOf(got.result), kind);
    const Reply convert = RunOne(ConvertRequest{Q(A * B), kind, out.sequence, true});
    ASSERT_TRUE(std::holds_alternative<ConvertReply>(convert));
    EXPECT_LT(Back(got.result).AngleTo(Back(std::get<ConvertReply>(convert).result)), 1e-15) << ToString(kind);
  }
}

TEST(AlgebraTest, ApplyRotatesFreeVectors) {
  const Rotation R = *Rotation::FromAxisAngle({0, 0, 1}, kPi / 2);
  const VectorsReply v = Ok<VectorsReply>(ApplyRequest{Q(R), {{1, 0, 0}, {0, 2, 0}}});
  ASSERT_EQ(v.vectors.size(), 2u);
  EXPECT_LT((v.vectors[0] - Eigen::Vector3d(0, 1, 0)).norm(), 1e-15);
  EXPECT_LT((v.vectors[1] - Eigen::Vector3d(-2, 0, 0)).norm(), 1e-15);
}

TEST(AlgebraTest, SlerpHitsItsEndsAndTakesTheShortArc) {
  const Rotation a = *Rotation::FromRollPitchYaw(0, 0, 0.2);
  const Rotation b = *Rotation::FromRollPitchYaw(0, 0, -0.4);
  // b given as −q: the same rotation, so the arc must still be the short one (0.6 rad).
  const Eigen::Quaterniond& qb = b.quaternion();
  const RotationRep minus_b = QuaternionRep{{-qb.w(), -qb.x(), -qb.y(), -qb.z()}};
  const RotationListReply r = Ok<RotationListReply>(SlerpRequest{Q(a), minus_b, {0, 0.5, 1}, {}});
  ASSERT_EQ(r.results.size(), 3u);
  EXPECT_LT(Back(r.results[0].result).AngleTo(a), 1e-15);
  EXPECT_LT(Back(r.results[1].result).AngleTo(*Rotation::FromRollPitchYaw(0, 0, -0.1)), 1e-15);
  EXPECT_LT(Back(r.results[2].result).AngleTo(b), 1e-15);
}

TEST(AlgebraTest, AngleIsGeodesicAndSymmetric) {
  for (const Rotation& a : Samples()) {
    for (const Rotation& b : {Rotation(), *Rotation::FromRollPitchYaw(1, 2, 3)}) {
      const double ab = Ok<AngleReply>(AngleRequest{Q(a), Q(b)}).angle_rad;
      const double ba = Ok<AngleReply>(AngleRequest{Q(b), Q(a)}).angle_rad;
      EXPECT_NEAR(ab, ba, 1e-15);
      EXPECT_GE(ab, 0);
      EXPECT_LE(ab, kPi);
      EXPECT_NEAR(ab, a.AngleTo(b), 1e-15);  // the input went through FromQuaternion's renormalisation
    }
  }
}

TEST(AlgebraTest, MeanOfTwoRotationsAboutOneAxisIsTheMiddle) {
  const ConvertReply m = Ok<ConvertReply>(MeanRequest{
      {RotationVectorRep{{0, 0, 0.1}}, RotationVectorRep{{0, 0, 0.3}}}, std::nullopt, {RotationKind::kRotationVector, "", false}});
  const auto& v = std::get<RotationVectorRep>(m.result).rotation_vector;
  EXPECT_LT((v - Eigen::Vector3d(0, 0, 0.2)).norm(), 1e-15);
  // Weight 0 removes a rotation.
  const ConvertReply w = Ok<ConvertReply>(MeanRequest{
      {RotationVectorRep{{0, 0, 0.1}}, RotationVectorRep{{0, 0, 0.3}}}, std::vector<double>{0, 1}, {}});
  EXPECT_LT(Back(w.result).AngleTo(*Rotation::FromRotationVector({0, 0, 0.3})), 1e-15);
}

TEST(AlgebraTest, PoseComposeInverseAndInterpolate) {
  const PoseRep X{{1, 2, 3}, RpyRep{0, 0, 90, true}};
  const PoseReply inv = Ok<PoseReply>(InversePoseRequest{X, {}});
  EXPECT_LT((inv.pose.translation - Eigen::Vector3d(-2, 1, -3)).norm(), 1e-15);
  const PoseRep Xi{inv.pose.translation, inv.pose.rotation.result};
  const PoseReply I = Ok<PoseReply>(ComposePosesRequest{{X, Xi}, {}});
  EXPECT_LT(I.pose.translation.norm(), 1e-15);
  EXPECT_LT(Back(I.pose.rotation.result).AngleTo(Rotation()), 1e-15);

  const PoseRep A{{0, 0, 0}, QuaternionRep{}};
  const PoseRep B{{2, 4, -6}, RpyRep{0, 0, 90, true}};
  const PoseListReply half = Ok<PoseListReply>(InterpolateRequest{A, B, {0, 0.5, 1}, {RotationKind::kRpy, "", true}});
  ASSERT_EQ(half.poses.size(), 3u);
  EXPECT_LT((half.poses[1].translation - Eigen::Vector3d(1, 2, -3)).norm(), 1e-15);
  EXPECT_NEAR(std::get<RpyRep>(half.poses[1].rotation.result).yaw, 45, 1e-12);
  EXPECT_LT((half.poses[2].translation - Eigen::Vector3d(2, 4, -6)).norm(), 1e-15);
}

TEST(AlgebraTest, GimbalLockIsFlaggedPerResult) {
  const RepOutput zyx{RotationKind::kEuler, "ZYX", false};
  const RotationListReply r = Ok<RotationListReply>(
      SlerpRequest{QuaternionRep{}, RpyRep{0, kPi / 2, 0, false}, {0, 1}, zyx});
  ASSERT_EQ(r.results.size(), 2u);
  EXPECT_FALSE(r.results[0].gimbal_lock);
  EXPECT_TRUE(r.results[1].gimbal_lock);
}

TEST(AlgebraTest, RefusalsNameTheField) {
  const RotationRep I = QuaternionRep{};
  const RotationRep zero = QuaternionRep{{0, 0, 0, 0}};
  MatrixRep reflection;
  reflection.rows[2][2] = -1;
  const double nan = std::nan("");
  EXPECT_THAT(Refusal(ComposeRequest{{}, {}}), HasSubstr("field \"rotations\" must not be empty"));
  EXPECT_THAT(Refusal(ComposeRequest{{I, zero}, {}}), HasSubstr("rotations[1].quaternion: quaternion norm 0"));
  EXPECT_THAT(Refusal(ComposeRequest{{reflection}, {}}), HasSubstr("rotations[0].matrix: "));
  EXPECT_THAT(Refusal(ComposeRequest{std::vector<RotationRep>(kMaxAlgebraItems + 1, I), {}}),
              HasSubstr("holds 4097 items, more than the limit of 4096"));
  EXPECT_THAT(Refusal(InverseRequest{I, {RotationKind::kEuler, "", false}}), HasSubstr("needs a sequence"));
  EXPECT_THAT(Refusal(ApplyRequest{I, {}}), HasSubstr("field \"vectors\" must not be empty"));
  EXPECT_THAT(Refusal(ApplyRequest{I, {{0, 0, nan}}}), HasSubstr("field \"vectors[0][2]\" must be finite, got nan"));
  EXPECT_THAT(Refusal(SlerpRequest{I, I, {0.5, 1.5}, {}}), HasSubstr("field \"t[1]\" must be in [0, 1], got 1.5"));
  EXPECT_THAT(Refusal(SlerpRequest{I, I, {nan}, {}}), HasSubstr("field \"t[0]\" must be finite"));
  EXPECT_THAT(Refusal(SlerpRequest{I, zero, {0}, {}}), HasSubstr("b.quaternion: "));
  EXPECT_THAT(Refusal(AngleRequest{RpyRep{nan, 0, 0, false}, I}), HasSubstr("field \"a.rpy.roll\" must be finite"));
  EXPECT_THAT(Refusal(MeanRequest{{I, I}, std::vector<double>{1, -1}, {}}),
              HasSubstr("field \"weights[1]\" must not be negative, got -1"));
  EXPECT_THAT(Refusal(MeanRequest{{I, I}, std::vector<double>{0, 0}, {}}), HasSubstr("must not be all zero"));
  EXPECT_THAT(Refusal(MeanRequest{{I, I}, std::vector<double>{1}, {}}), HasSubstr("one weight per rotation"));
  EXPECT_THAT(Refusal(MeanRequest{{I}, std::vector<double>{}, {}}), HasSubstr("field \"weights\" must not be empty"));
  EXPECT_THAT(Refusal(ComposePosesRequest{{PoseRep{{nan, 0, 0}, I}}, {}}),
              HasSubstr("field \"poses[0].translation.x\" must be finite"));
  EXPECT_THAT(Refusal(ComposePosesRequest{{PoseRep{{1e308, 0, 0}, I}, PoseRep{{1e308, 0, 0}, I}}, {}}),
              HasSubstr("overflowed"));
  EXPECT_THAT(Refusal(InversePoseRequest{PoseRep{{0, 0, 0}, reflection}, {}}), HasSubstr("pose.rotation.matrix: "));
  EXPECT_THAT(Refusal(InterpolateRequest{PoseRep{}, PoseRep{}, {-0.5}, {}}), HasSubstr("field \"t[0]\" must be in [0, 1]"));
}

TEST(AlgebraTest, OpNames) {
  EXPECT_EQ(OpName(ComposeRequest{}), "compose");
  EXPECT_EQ(OpName(ComposePosesRequest{}), "compose");
  EXPECT_EQ(OpName(InverseRequest{}), "inverse");
  EXPECT_EQ(OpName(InversePoseRequest{}), "inverse");
  EXPECT_EQ(OpName(ApplyRequest{}), "apply");
  EXPECT_EQ(OpName(SlerpRequest{}), "slerp");
  EXPECT_EQ(OpName(AngleRequest{}), "angle");
  EXPECT_EQ(OpName(MeanRequest{}), "mean");
  EXPECT_EQ(OpName(InterpolateRequest{}), "interpolate");
}

}  // namespace
}  // namespace framegraph::core
