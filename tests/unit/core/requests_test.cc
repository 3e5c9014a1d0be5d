#include "framegraph/core/requests.h"

#include <cmath>
#include <numbers>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/core/str_cat.h"

namespace framegraph::core {
namespace {

// Frames in these tests: W world, A/B generic, R robot, P/Q parents, C child, L laser.

using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

SetRequest MakeSet(std::string parent, std::string child, double stamp_s, Eigen::Vector3d p,
                   QuaternionWxyz q = {}, bool is_static = false) {
  SetRequest s;
  s.parent = std::move(parent);
  s.child = std::move(child);
  s.stamp = FromSeconds(stamp_s);
  s.p_PoCo_P = p;
  s.q_PC = q;
  s.is_static = is_static;
  return s;
}

TransformQuery Query(std::string target, std::string source, double time_s = 0) {
  TransformQuery q;
  q.target = std::move(target);
  q.source = std::move(source);
  q.time = FromSeconds(time_s);
  return q;
}

TransformQuery TravelQuery(std::string target, double target_time_s, std::string source, double source_time_s,
                           std::string fixed) {
  TransformQuery q = Query(std::move(target), std::move(source), target_time_s);
  q.time_travel = TimeTravel{FromSeconds(source_time_s), std::move(fixed)};
  return q;
}

void ExpectSetOk(FrameGraph& graph, const SetRequest& s) {
  const Reply r = Execute(graph, s);
  ASSERT_TRUE(std::holds_alternative<SetReply>(r)) << (IsError(r) ? std::get<Error>(r).message : "");
}

// By value: callers pass a temporary Reply.
Error ExpectError(const Reply& r, ErrorCode code) {
  EXPECT_TRUE(IsError(r));
  if (!IsError(r)) return {};
  EXPECT_EQ(std::get<Error>(r).code, code) << std::get<Error>(r).message;
  return std::get<Error>(r);
}

StampedTransform ExpectLookup(FrameGraph& graph, const TransformQuery& q) {
  const Reply r = Execute(graph, LookupRequest{q});
  EXPECT_TRUE(std::holds_alternative<LookupReply>(r)) << (IsError(r) ? std::get<Error>(r).message : "");
  if (!std::holds_alternative<LookupReply>(r)) return {};
  return std::get<LookupReply>(r).transform;
}

void ExpectVec(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol = kTol) {
  EXPECT_NEAR(got.x(), want.x(), tol) << got.transpose();
  EXPECT_NEAR(got.y(), want.y(), tol) << got.transpose();
  EXPECT_NEAR(got.z(), want.z(), tol) << got.transpose();
}

// q and −q are one rotation: compare with 1 − |⟨q1, q2⟩|.
void ExpectQuat(const Eigen::Quaterniond& got, double w, double x, double y, double z, double tol = kTol) {
  const double dot = got.w() * w + got.x() * x + got.y() * y + got.z() * z;
  EXPECT_NEAR(std::abs(dot), 1.0, tol) << got.coeffs().transpose();
  EXPECT_GE(got.w(), 0.0);
}

// The interpolation example of docs/tf2_semantics.md ("Interpolation"): a→b identity at 1 s, t=(2,4,−6) and yaw 90° at 3 s.
class InterpolationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ExpectSetOk(graph_, MakeSet("a", "b", 1, Eigen::Vector3d::Zero()));
    const double h = std::sqrt(0.5);
    ExpectSetOk(graph_, MakeSet("a", "b", 3, Eigen::Vector3d(2, 4, -6), QuaternionWxyz{h, 0, 0, h}));
  }
  FrameGraph graph_;
};

TEST_F(InterpolationTest, LookupInterpolatesLinearlyAndBySlerp) {
  const StampedTransform X_AB = ExpectLookup(graph_, Query("a", "b", 2));
  EXPECT_EQ(X_AB.stamp, FromSeconds(2));
  ExpectVec(X_AB.X_target_source.translation(), Eigen::Vector3d(1, 2, -3));
  // yaw 45°: (w, z) = (cos 22.5°, sin 22.5°) = (0.923880, 0.382683).
  ExpectQuat(X_AB.X_target_source.rotation().quaternion(), std::cos(kPi / 8), 0, 0, std::sin(kPi / 8));
}

TEST_F(InterpolationTest, LookupInverseDirection) {
  const StampedTransform X_BA = ExpectLookup(graph_, Query("b", "a", 2));
  // −R(−45°)·(1,2,−3) = −(3/√2, 1/√2, −3) = (−2.121320, −0.707107, 3).
  ExpectVec(X_BA.X_target_source.translation(), Eigen::Vector3d(-3 / std::sqrt(2.0), -1 / std::sqrt(2.0), 3));
  ExpectQuat(X_BA.X_target_source.rotation().quaternion(), std::cos(kPi / 8), 0, 0, -std::sin(kPi / 8));
}

TEST_F(InterpolationTest, TimeZeroIsLatest) {
  const StampedTransform X_AB = ExpectLookup(graph_, Query("a", "b", 0));
  EXPECT_EQ(X_AB.stamp, FromSeconds(3));
  ExpectVec(X_AB.X_target_source.translation(), Eigen::Vector3d(2, 4, -6));
}

TEST_F(InterpolationTest, ErrorsPassThroughWithTheirClass) {
  const Error future = ExpectError(Execute(graph_, LookupRequest{Query("a", "b", 4)}), ErrorCode::kExtrapolation);
  EXPECT_EQ(future.extrapolation, ExtrapolationKind::kFuture);
  const Error past = ExpectError(Execute(graph_, LookupRequest{Query("a", "b", 0.5)}), ErrorCode::kExtrapolation);
  EXPECT_EQ(past.extrapolation, ExtrapolationKind::kPast);
  const Error unknown = ExpectError(Execute(graph_, LookupRequest{Query("a", "nope")}), ErrorCode::kLookup);
  EXPECT_EQ(unknown.message, "\"nope\" passed to lookupTransform argument source_frame does not exist. ");
  ExpectSetOk(graph_, MakeSet("x", "y", 1, Eigen::Vector3d::Zero()));
  ExpectError(Execute(graph_, LookupRequest{Query("a", "y", 1)}), ErrorCode::kConnectivity);
  ExpectError(Execute(graph_, LookupRequest{Query("", "b")}), ErrorCode::kInvalidArgument);
}

TEST_F(InterpolationTest, NegativeTimesAreRejectedByFieldName) {
  EXPECT_EQ(ExpectError(Execute(graph_, LookupRequest{Query("a", "b", -1)}), ErrorCode::kInvalidArgument).message,
            "field \"time\" must not be negative, got -1.000000 s");
  EXPECT_THAT(ExpectError(Execute(graph_, LookupRequest{TravelQuery("a", 1, "b", -2, "a")}), ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("field \"source_time\" must not be negative"));
  EXPECT_THAT(ExpectError(Execute(graph_, LookupRequest{TravelQuery("a", -1, "b", 2, "a")}), ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("field \"target_time\" must not be negative"));
  EXPECT_THAT(ExpectError(Execute(graph_, MakeSet("a", "b", -1, Eigen::Vector3d::Zero())), ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("field \"stamp\" must not be negative"));
}

// Issue 11 §5: 4294967297.25 s used to wrap to 1.25 on the wire while `batch --local` kept it.
// Every time of every op is refused past the wire's int32 seconds, with ValidateWireTime's text.
TEST(ExecuteWireTimeTest, TimesBeyondTheWireAreRefusedInEveryField) {
  FrameGraph graph;
  ExpectSetOk(graph, MakeSet("a", "b", 1, Eigen::Vector3d::Zero()));
  const double kPastWire = 4294967297.25;
  const std::string text =
      "is outside the range the DDS wire carries: 4294967297.250000 s is not in [-2147483648, 2147483648) s "
      "(int32 seconds, as ROS 2 stamps)";
  EXPECT_EQ(ExpectError(Execute(graph, MakeSet("a", "b", kPastWire, Eigen::Vector3d::Zero())),
                        ErrorCode::kInvalidArgument)
                .message,
            "field \"stamp\" " + text);
  EXPECT_EQ(ExpectError(Execute(graph, LookupRequest{Query("a", "b", kPastWire)}), ErrorCode::kInvalidArgument).message,
            "field \"time\" " + text);
  EXPECT_THAT(ExpectError(Execute(graph, LookupRequest{TravelQuery("a", kPastWire, "b", 1, "a")}),
                          ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("field \"target_time\" is outside"));
  EXPECT_THAT(ExpectError(Execute(graph, LookupRequest{TravelQuery("a", 1, "b", kPastWire, "a")}),
                          ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("field \"source_time\" is outside"));
  const TransformPointRequest point{Query("a", "b", kPastWire), Eigen::Vector3d::Zero()};
  EXPECT_THAT(ExpectError(Execute(graph, point), ErrorCode::kInvalidArgument).message, HasSubstr("field \"time\" is outside"));
  const Reply can = Execute(graph, CanTransformRequest{Query("a", "b", kPastWire)});
  ASSERT_TRUE(std::holds_alternative<CanTransformReply>(can));
  EXPECT_THAT(std::get<CanTransformReply>(can).reason->message, HasSubstr("field \"time\" is outside"));
  // The last second the wire carries is accepted (and stored: not old, not wrapped).
  ExpectSetOk(graph, MakeSet("a", "c", 2147483647.5, Eigen::Vector3d(1, 0, 0)));
  EXPECT_EQ(ExpectLookup(graph, Query("a", "c", 2147483647.5)).stamp, FromSeconds(2147483647.5));
  ExpectError(Execute(graph, MakeSet("a", "c", 2147483648.0, Eigen::Vector3d::Zero())), ErrorCode::kInvalidArgument);
}

// Issue 11 §5: NaN anywhere is INVALID_ARGUMENT naming the field, for every numeric field of every
// op, as the JSON codec would name it (the DDS wire can carry NaN, JSON cannot).
TEST(ExecuteNanTest, EveryNumericFieldIsCheckedByName) {
  const double nan = std::nan("");
  FrameGraph graph;
  ExpectSetOk(graph, MakeSet("t", "s", 1, Eigen::Vector3d::Zero()));
  const auto expect_named = [&](const Request& request, const std::string& field) {
    const Reply r = Execute(graph, request);
    ASSERT_TRUE(IsError(r)) << field;
    EXPECT_EQ(std::get<Error>(r).code, ErrorCode::kInvalidArgument) << field;
    EXPECT_EQ(std::get<Error>(r).message, "field \"" + field + "\" must be finite, got nan");
  };
  const char* kXyz[] = {"x", "y", "z"};
  for (Eigen::Index i = 0; i < 3; ++i) {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    v(i) = nan;
    expect_named(MakeSet("t", "s", 2, v), StrCat("translation.", kXyz[i]));
    expect_named(TransformPointRequest{Query("t", "s", 1), v}, StrCat("point.", kXyz[i]));
    expect_named(TransformPointRequest{Query("t", "s", 1), PoseInput{v, {}}}, StrCat("pose.position.", kXyz[i]));
    expect_named(ConvertRequest{RotationVectorRep{v}, RotationKind::kQuaternion, "", false},
                 StrCat("from.rotation_vector[", std::to_string(i), "]"));
    expect_named(ConvertRequest{AxisAngleRep{v, 1, false}, RotationKind::kQuaternion, "", false},
                 StrCat("from.axis_angle.axis[", std::to_string(i), "]"));
    EulerRep euler{"ZYX", {0, 0, 0}, false};
    euler.angles[static_cast<std::size_t>(i)] = nan;
    expect_named(ConvertRequest{euler, RotationKind::kQuaternion, "", false},
                 StrCat("from.euler.angles[", std::to_string(i), "]"));
    for (std::size_t j = 0; j < 3; ++j) {
      MatrixRep m;
      m.rows[static_cast<std::size_t>(i)][j] = nan;
      expect_named(ConvertRequest{m, RotationKind::kQuaternion, "", false},
                   StrCat("from.matrix[", std::to_string(i), "][", std::to_string(j), "]"));
    }
  }
  const char* kWxyz[] = {"w", "x", "y", "z"};
  for (int i = 0; i < 4; ++i) {
    QuaternionWxyz q;
    (i == 0 ? q.w : i == 1 ? q.x : i == 2 ? q.y : q.z) = nan;
    expect_named(MakeSet("t", "s", 2, Eigen::Vector3d::Zero(), q), StrCat("rotation.", kWxyz[i]));
    expect_named(TransformPointRequest{Query("t", "s", 1), PoseInput{Eigen::Vector3d::Zero(), q}},
                 StrCat("pose.orientation.", kWxyz[i]));
    expect_named(ConvertRequest{QuaternionRep{q}, RotationKind::kMatrix, "", false},
                 StrCat("from.quaternion.", kWxyz[i]));
  }
  expect_named(ConvertRequest{RpyRep{nan, 0, 0, false}, RotationKind::kQuaternion, "", false}, "from.rpy.roll");
  expect_named(ConvertRequest{RpyRep{0, nan, 0, false}, RotationKind::kQuaternion, "", false}, "from.rpy.pitch");
  expect_named(ConvertRequest{RpyRep{0, 0, nan, false}, RotationKind::kQuaternion, "", false}, "from.rpy.yaw");
  expect_named(ConvertRequest{AxisAngleRep{Eigen::Vector3d::UnitX(), nan, false}, RotationKind::kQuaternion, "", false},
               "from.axis_angle.angle");
  // Infinities too.
  const Reply inf = Execute(graph, MakeSet("t", "s", 2, Eigen::Vector3d(0, -HUGE_VAL, 0)));
  EXPECT_EQ(std::get<Error>(inf).message, "field \"translation.y\" must be finite, got -inf");
  // Nothing was stored by the refused sets.
  EXPECT_EQ(graph.Frames().at(0).sample_count, 1U);
}

// ------------------------------------------------------------------------------- set

TEST(ExecuteSetTest, NormalisesANonUnitQuaternionAsRos2Does) {
  FrameGraph graph;
  ExpectSetOk(graph, MakeSet("w", "b", 1, Eigen::Vector3d::Zero(), QuaternionWxyz{4, 1, 2, 3}));
  const StampedTransform X = ExpectLookup(graph, Query("w", "b", 1));
  const double n = std::sqrt(30.0);
  ExpectQuat(X.X_target_source.rotation().quaternion(), 4 / n, 1 / n, 2 / n, 3 / n);
  EXPECT_NEAR(X.X_target_source.rotation().quaternion().norm(), 1.0, 1e-15);
}

TEST(ExecuteSetTest, RejectsAZeroQuaternionAndNamesTheField) {
  FrameGraph graph;
  const Error e = ExpectError(Execute(graph, MakeSet("w", "b", 1, Eigen::Vector3d::Zero(), QuaternionWxyz{0, 0, 0, 0})),
                               ErrorCode::kInvalidArgument);
  EXPECT_THAT(e.message, HasSubstr("rotation: "));
  ExpectError(Execute(graph, LookupRequest{Query("w", "b")}), ErrorCode::kLookup);  // nothing was stored
}

TEST(ExecuteSetTest, RejectsNonFiniteNumbers) {
  FrameGraph graph;
  const double nan = std::nan("");
  EXPECT_THAT(ExpectError(Execute(graph, MakeSet("w", "b", 1, Eigen::Vector3d(nan, 0, 0))), ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("field \"translation.x\" must be finite"));
  EXPECT_THAT(ExpectError(Execute(graph, MakeSet("w", "b", 1, Eigen::Vector3d::Zero(), QuaternionWxyz{nan, 0, 0, 0})),
                          ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("field \"rotation.w\" must be finite"));
}

TEST(ExecuteSetTest, GraphRulesPassThrough) {
  FrameGraph graph;
  ExpectError(Execute(graph, MakeSet("a", "a", 1, Eigen::Vector3d::Zero())), ErrorCode::kInvalidArgument);
  ExpectError(Execute(graph, MakeSet("/a", "b", 1, Eigen::Vector3d::Zero())), ErrorCode::kInvalidArgument);
  ExpectSetOk(graph, MakeSet("a", "b", 1, Eigen::Vector3d::Zero()));
  EXPECT_THAT(ExpectError(Execute(graph, MakeSet("b", "a", 1, Eigen::Vector3d::Zero())), ErrorCode::kInvalidArgument)
                  .message,
              HasSubstr("loop"));
}

TEST(ExecuteSetTest, StaticEdgesAnswerAtAnyTime) {
  FrameGraph graph;
  ExpectSetOk(graph, MakeSet("w", "l", 0, Eigen::Vector3d(0.2, 0, 0.3), {}, /*is_static=*/true));
  ExpectVec(ExpectLookup(graph, Query("w", "l", 123.5)).X_target_source.translation(), Eigen::Vector3d(0.2, 0, 0.3));
}

// ------------------------------------------------------------------------------- time travel

class TimeTravelTest : public ::testing::Test {
 protected:
  // docs/tf2_semantics.md ("Time travel"): world→robot at x = t for t = 1..10.
  void SetUp() override {
    for (int t = 1; t <= 10; ++t) ExpectSetOk(graph_, MakeSet("world", "robot", t, Eigen::Vector3d(t, 0, 0)));
  }
  FrameGraph graph_;
};

TEST_F(TimeTravelTest, ThroughAFixedFrame) {
  const StampedTransform X = ExpectLookup(graph_, TravelQuery("robot", 5, "robot", 3, "world"));
  EXPECT_EQ(X.stamp, FromSeconds(5));
  ExpectVec(X.X_target_source.translation(), Eigen::Vector3d(-2, 0, 0));
}

TEST_F(TimeTravelTest, TargetTimeZeroIsLatest) {
  const StampedTransform X = ExpectLookup(graph_, TravelQuery("robot", 0, "robot", 3, "world"));
  EXPECT_EQ(X.stamp, FromSeconds(10));
  ExpectVec(X.X_target_source.translation(), Eigen::Vector3d(-7, 0, 0));
}

TEST_F(TimeTravelTest, ExtrapolationNamesTheFailingSubLookup) {
  const Error e = ExpectError(Execute(graph_, LookupRequest{TravelQuery("robot", 5, "robot", 30, "world")}),
                               ErrorCode::kExtrapolation);
  EXPECT_EQ(e.extrapolation, ExtrapolationKind::kFuture);
  EXPECT_THAT(e.message, HasSubstr("when looking up transform from frame [robot] to frame [world]"));
}

TEST_F(TimeTravelTest, CanTransformTimeTravel) {
  EXPECT_TRUE(std::get<CanTransformReply>(Execute(graph_, CanTransformRequest{TravelQuery("robot", 5, "robot", 3, "world")}))
                  .possible());
  const auto no = std::get<CanTransformReply>(
      Execute(graph_, CanTransformRequest{TravelQuery("robot", 5, "robot", 30, "world")}));
  ASSERT_FALSE(no.possible());
  EXPECT_EQ(no.reason->code, ErrorCode::kExtrapolation);
}

// ------------------------------------------------------------------------------- can_transform

TEST(ExecuteCanTransformTest, NeverAnErrorReply) {
  FrameGraph graph;
  ExpectSetOk(graph, MakeSet("w", "b", 1, Eigen::Vector3d::Zero()));
  const auto yes = std::get<CanTransformReply>(Execute(graph, CanTransformRequest{Query("w", "b", 1)}));
  EXPECT_TRUE(yes.possible());
  EXPECT_FALSE(yes.reason.has_value());

  const auto unknown = std::get<CanTransformReply>(Execute(graph, CanTransformRequest{Query("w", "nope")}));
  ASSERT_FALSE(unknown.possible());
  EXPECT_EQ(unknown.reason->code, ErrorCode::kLookup);
  EXPECT_THAT(unknown.reason->message, HasSubstr("canTransform argument source_frame"));

  const auto future = std::get<CanTransformReply>(Execute(graph, CanTransformRequest{Query("w", "b", 2)}));
  ASSERT_FALSE(future.possible());
  EXPECT_EQ(future.reason->code, ErrorCode::kExtrapolation);

  const auto bad_name = std::get<CanTransformReply>(Execute(graph, CanTransformRequest{Query("", "b")}));
  EXPECT_FALSE(bad_name.possible());
  const auto negative = std::get<CanTransformReply>(Execute(graph, CanTransformRequest{Query("w", "b", -1)}));
  ASSERT_FALSE(negative.possible());
  EXPECT_EQ(negative.reason->code, ErrorCode::kInvalidArgument);

  // tf2: target == source is possible even for frames never seen.
  EXPECT_TRUE(std::get<CanTransformReply>(Execute(graph, CanTransformRequest{Query("zz", "zz")})).possible());
}

// ------------------------------------------------------------------------------- transform_point

class TransformPointTest : public ::testing::Test {
 protected:
  // docs/tf2_semantics.md ("doTransform"): X_TS = 180° about x, t = (10, 20, 30).
  void SetUp() override {
    ExpectSetOk(graph_, MakeSet("t", "s", 2, Eigen::Vector3d(10, 20, 30), QuaternionWxyz{0, 1, 0, 0}));
  }
  FrameGraph graph_;
};

TEST_F(TransformPointTest, Point) {
  TransformPointRequest request{Query("t", "s", 0), Eigen::Vector3d(1, 2, 3)};
  const Reply r = Execute(graph_, request);
  ASSERT_TRUE(std::holds_alternative<TransformPointReply>(r));
  const auto& reply = std::get<TransformPointReply>(r);
  EXPECT_EQ(reply.stamp, FromSeconds(2));
  ExpectVec(std::get<Eigen::Vector3d>(reply.output), Eigen::Vector3d(11, 18, 27));
}

TEST_F(TransformPointTest, Pose) {
  // X_SQ: at (1, 2, 3), rotated 90° about z. X_TQ = X_TS * X_SQ: position (11, 18, 27); orientation
  // q_TS ⊗ q_SQ = (0,1,0,0) ⊗ (h,0,0,h) with h = √½: (w,x,y,z) = (0, h, −h, 0).
  const double h = std::sqrt(0.5);
  TransformPointRequest request{Query("t", "s", 2), PoseInput{Eigen::Vector3d(1, 2, 3), QuaternionWxyz{h, 0, 0, h}}};
  const Reply r = Execute(graph_, request);
  ASSERT_TRUE(std::holds_alternative<TransformPointReply>(r));
  const auto& pose = std::get<PoseOutput>(std::get<TransformPointReply>(r).output);
  ExpectVec(pose.position, Eigen::Vector3d(11, 18, 27));
  ExpectQuat(pose.orientation.quaternion(), 0, h, -h, 0);
  // Check through the action too: Q's x axis (1,0,0) → S: (0,1,0) → T: (0,−1,0).
  ExpectVec(pose.orientation * Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, -1, 0));
}

TEST_F(TransformPointTest, BadInputIsReportedBeforeTheLookup) {
  TransformPointRequest zero_q{Query("t", "unknown"), PoseInput{Eigen::Vector3d::Zero(), QuaternionWxyz{0, 0, 0, 0}}};
  EXPECT_THAT(ExpectError(Execute(graph_, zero_q), ErrorCode::kInvalidArgument).message, HasSubstr("pose.orientation"));
  TransformPointRequest nan_p{Query("t", "s"), Eigen::Vector3d(std::nan(""), 0, 0)};
  ExpectError(Execute(graph_, nan_p), ErrorCode::kInvalidArgument);
}

TEST_F(TransformPointTest, LookupErrorsPassThrough) {
  // One sample must match the time exactly (tf2): no_data, not future.
  TransformPointRequest request{Query("t", "s", 5), Eigen::Vector3d(1, 2, 3)};
  EXPECT_EQ(ExpectError(Execute(graph_, request), ErrorCode::kExtrapolation).extrapolation, ExtrapolationKind::kNoData);
  TransformPointRequest unknown{Query("t", "nope"), Eigen::Vector3d(1, 2, 3)};
  ExpectError(Execute(graph_, unknown), ErrorCode::kLookup);
}

TEST(ExecuteOverflowTest, ResultsThatOverflowAreErrorsNotInfinities) {
  FrameGraph graph;
  ExpectSetOk(graph, MakeSet("a", "b", 1, Eigen::Vector3d(1.7e308, 0, 0)));
  ExpectSetOk(graph, MakeSet("b", "c", 1, Eigen::Vector3d(1.7e308, 0, 0)));
  EXPECT_THAT(ExpectError(Execute(graph, LookupRequest{Query("a", "c", 1)}), ErrorCode::kInvalidArgument).message,
              HasSubstr("not finite"));
  TransformPointRequest request{Query("a", "b", 1), Eigen::Vector3d(1.7e308, 0, 0)};
  EXPECT_THAT(ExpectError(Execute(graph, request), ErrorCode::kInvalidArgument).message, HasSubstr("not finite"));
}

// ------------------------------------------------------------------------------- frames

TEST(ExecuteFramesTest, ListsFramesWithParentsAndStamps) {
  FrameGraph graph;
  ExpectSetOk(graph, MakeSet("w", "b", 1, Eigen::Vector3d::Zero()));
  ExpectSetOk(graph, MakeSet("w", "b", 2.5, Eigen::Vector3d::Zero()));
  ExpectSetOk(graph, MakeSet("b", "l", 0, Eigen::Vector3d::Zero(), {}, true));
  const Reply r = Execute(graph, FramesRequest{});
  ASSERT_TRUE(std::holds_alternative<FramesReply>(r));
  const auto& frames = std::get<FramesReply>(r).frames;
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].name, "b");
  EXPECT_EQ(frames[0].parent, "w");
  EXPECT_FALSE(frames[0].is_static);
  EXPECT_EQ(frames[0].latest_stamp, FromSeconds(2.5));
  EXPECT_EQ(frames[1].name, "l");
  EXPECT_TRUE(frames[1].is_static);
}

// ------------------------------------------------------------------------------- convert

ConvertReply ExpectConvert(const ConvertRequest& request) {
  FrameGraph graph;
  const Reply r = Execute(graph, request);
  EXPECT_TRUE(std::holds_alternative<ConvertReply>(r)) << (IsError(r) ? std::get<Error>(r).message : "");
  if (!std::holds_alternative<ConvertReply>(r)) return {};
  return std::get<ConvertReply>(r);
}

Error ExpectConvertError(const ConvertRequest& request) {
  FrameGraph graph;
  const Reply r = Execute(graph, request);
  EXPECT_TRUE(IsError(r));
  if (!IsError(r)) return {};
  EXPECT_EQ(std::get<Error>(r).code, ErrorCode::kInvalidArgument);
  return std::get<Error>(r);
}

TEST(ExecuteConvertTest, RpyToQuaternionMatchesTf2SetRpy) {
  // tf2 setRPY(0.1, 0.2, 0.3) = (x, y, z, w) = (0.034271, 0.106021, 0.143572, 0.983347); here
  // checked to full precision against the half-angle formula (docs/conventions.md, "Roll-pitch-yaw").
  const double cr = std::cos(0.05), sr = std::sin(0.05), cp = std::cos(0.1), sp = std::sin(0.1), cy = std::cos(0.15),
               sy = std::sin(0.15);
  const ConvertReply r = ExpectConvert(ConvertRequest{RpyRep{0.1, 0.2, 0.3, false}, RotationKind::kQuaternion, "", false});
  const auto& q = std::get<QuaternionRep>(r.result).q;
  EXPECT_NEAR(q.w, cr * cp * cy + sr * sp * sy, kTol);
  EXPECT_NEAR(q.x, sr * cp * cy - cr * sp * sy, kTol);
  EXPECT_NEAR(q.y, cr * sp * cy + sr * cp * sy, kTol);
  EXPECT_NEAR(q.z, cr * cp * sy - sr * sp * cy, kTol);
  EXPECT_NEAR(q.w, 0.983347, 1e-6);
  EXPECT_NEAR(q.x, 0.034271, 1e-6);
  EXPECT_FALSE(r.gimbal_lock);
}

TEST(ExecuteConvertTest, DegreesInAndOut) {
  // rpy (90°, 0, 45°) = Rz(45°)·Rx(90°) = (w, x, y, z) = (c45·c22.5, s45·c22.5, s45·s22.5, c45·s22.5).
  const ConvertReply r = ExpectConvert(ConvertRequest{RpyRep{90, 0, 45, true}, RotationKind::kQuaternion, "", false});
  const auto& q = std::get<QuaternionRep>(r.result).q;
  const double c45 = std::sqrt(0.5), c = std::cos(kPi / 8), s = std::sin(kPi / 8);
  EXPECT_NEAR(q.w, c45 * c, kTol);
  EXPECT_NEAR(q.x, c45 * c, kTol);
  EXPECT_NEAR(q.y, c45 * s, kTol);
  EXPECT_NEAR(q.z, c45 * s, kTol);

  const ConvertReply back = ExpectConvert(ConvertRequest{QuaternionRep{{q.w, q.x, q.y, q.z}}, RotationKind::kRpy, "", true});
  const auto& rpy = std::get<RpyRep>(back.result);
  EXPECT_TRUE(rpy.degrees);
  EXPECT_NEAR(rpy.roll, 90, 1e-10);
  EXPECT_NEAR(rpy.pitch, 0, 1e-10);
  EXPECT_NEAR(rpy.yaw, 45, 1e-10);
}

TEST(ExecuteConvertTest, DegreesOnAxisAngle) {
  // 90° is π/2 to the last bit or two (the value also passes through a quaternion).
  const ConvertReply r =
      ExpectConvert(ConvertRequest{AxisAngleRep{Eigen::Vector3d(0, 0, 1), 90, true}, RotationKind::kRotationVector, "", false});
  ExpectVec(std::get<RotationVectorRep>(r.result).rotation_vector, Eigen::Vector3d(0, 0, kPi / 2), 1e-15);
  const ConvertReply d = ExpectConvert(
      ConvertRequest{RotationVectorRep{Eigen::Vector3d(0, 0, kPi / 2)}, RotationKind::kAxisAngle, "", true});
  EXPECT_NEAR(std::get<AxisAngleRep>(d.result).angle, 90.0, 1e-13);
  EXPECT_TRUE(std::get<AxisAngleRep>(d.result).degrees);
}

TEST(ExecuteConvertTest, EulerCarriesSequenceAndFlagsGimbalLock) {
  const double h = std::sqrt(0.5);
  // 90° about y: ZYX (0, 90°, 0), at the Tait–Bryan lock.
  const ConvertReply r =
      ExpectConvert(ConvertRequest{QuaternionRep{{h, 0, h, 0}}, RotationKind::kEuler, "ZYX", true});
  const auto& e = std::get<EulerRep>(r.result);
  EXPECT_EQ(e.sequence, "ZYX");
  EXPECT_TRUE(e.degrees);
  EXPECT_TRUE(r.gimbal_lock);
  EXPECT_NEAR(e.angles[0], 0, 1e-10);
  EXPECT_NEAR(e.angles[1], 90, 1e-10);
  EXPECT_EQ(e.angles[2], 0);
  // Away from the lock: no flag.
  EXPECT_FALSE(ExpectConvert(ConvertRequest{RpyRep{0.1, 0.2, 0.3, false}, RotationKind::kEuler, "xyz", false}).gimbal_lock);
}

TEST(ExecuteConvertTest, ExtrinsicXyzEqualsIntrinsicZyxReversed) {
  // 'xyz'(a, b, c) == 'ZYX'(c, b, a) == rpy(a, b, c).
  const ConvertReply r =
      ExpectConvert(ConvertRequest{EulerRep{"xyz", {0.1, 0.2, 0.3}, false}, RotationKind::kEuler, "ZYX", false});
  const auto& e = std::get<EulerRep>(r.result);
  EXPECT_NEAR(e.angles[0], 0.3, kTol);
  EXPECT_NEAR(e.angles[1], 0.2, kTol);
  EXPECT_NEAR(e.angles[2], 0.1, kTol);
}

TEST(ExecuteConvertTest, MatrixAxisAngleRotationVector) {
  // Rx(90°): columns are the rotated axes: x → x, y → z, z → −y.
  MatrixRep m;
  m.rows = {{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};
  const ConvertReply aa = ExpectConvert(ConvertRequest{m, RotationKind::kAxisAngle, "", false});
  ExpectVec(std::get<AxisAngleRep>(aa.result).axis, Eigen::Vector3d(1, 0, 0));
  EXPECT_NEAR(std::get<AxisAngleRep>(aa.result).angle, kPi / 2, kTol);

  const ConvertReply back =
      ExpectConvert(ConvertRequest{RotationVectorRep{Eigen::Vector3d(kPi / 2, 0, 0)}, RotationKind::kMatrix, "", false});
  const auto& rows = std::get<MatrixRep>(back.result).rows;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) EXPECT_NEAR(rows[i][j], m.rows[i][j], kTol) << i << "," << j;
  }
}

TEST(ExecuteConvertTest, ValueErrors) {
  EXPECT_THAT(ExpectConvertError(ConvertRequest{QuaternionRep{{0, 0, 0, 0}}, RotationKind::kMatrix, "", false}).message,
              HasSubstr("from.quaternion: "));
  MatrixRep reflection;
  reflection.rows = {{{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  EXPECT_THAT(ExpectConvertError(ConvertRequest{reflection, RotationKind::kQuaternion, "", false}).message,
              HasSubstr("from.matrix: "));
  ExpectConvertError(ConvertRequest{AxisAngleRep{Eigen::Vector3d::Zero(), 1, false}, RotationKind::kQuaternion, "", false});
  ExpectConvertError(ConvertRequest{EulerRep{"ZZX", {0, 0, 0}, false}, RotationKind::kQuaternion, "", false});
  ExpectConvertError(ConvertRequest{RotationVectorRep{}, RotationKind::kEuler, "ABC", false});
  EXPECT_THAT(ExpectConvertError(ConvertRequest{RotationVectorRep{}, RotationKind::kEuler, "", false}).message,
              HasSubstr("needs a sequence"));
  EXPECT_THAT(ExpectConvertError(ConvertRequest{RotationVectorRep{}, RotationKind::kRpy, "ZYX", false}).message,
              HasSubstr("sequence applies only to conversions to euler"));
}

TEST(RotationKindTest, NamesRoundTrip) {
  for (RotationKind kind : {RotationKind::kQuaternion, RotationKind::kMatrix, RotationKind::kEuler, RotationKind::kRpy,
                            RotationKind::kAxisAngle, RotationKind::kRotationVector}) {
    EXPECT_EQ(ParseRotationKind(ToString(kind)), kind);
  }
  EXPECT_FALSE(ParseRotationKind("quat").has_value());
  EXPECT_EQ(KindOf(RotationRep(RpyRep{})), RotationKind::kRpy);
  EXPECT_EQ(KindOf(RotationRep(RotationVectorRep{})), RotationKind::kRotationVector);
}

TEST(OpNameTest, ContractSpellings) {
  EXPECT_EQ(OpName(SetRequest{}), "set");
  EXPECT_EQ(OpName(LookupRequest{}), "lookup");
  EXPECT_EQ(OpName(CanTransformRequest{}), "can_transform");
  EXPECT_EQ(OpName(TransformPointRequest{}), "transform_point");
  EXPECT_EQ(OpName(TransformPointRequest{{}, PoseInput{}}), "transform_pose");
  EXPECT_EQ(OpName(FramesRequest{}), "frames");
  EXPECT_EQ(OpName(ConvertRequest{}), "convert");
}

}  // namespace
}  // namespace framegraph::core
