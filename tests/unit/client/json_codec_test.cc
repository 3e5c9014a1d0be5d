#include "framegraph/client/json_codec.h"

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/core/str_cat.h"

namespace framegraph::client {
namespace {

using core::ErrorCode;
using ::testing::HasSubstr;

// Parses a line that must succeed and returns the request of type T.
template <typename T>
T ParseOk(std::string_view line) {
  core::Result<core::Request> r = ParseRequestLine(line);
  EXPECT_TRUE(r.ok()) << line << "\n -> " << (r.ok() ? "" : r.error().message);
  if (!r.ok()) return T{};
  EXPECT_TRUE(std::holds_alternative<T>(*r)) << line;
  if (!std::holds_alternative<T>(*r)) return T{};
  return std::get<T>(*r);
}

// Parses a line that must fail with `code`, and returns the message.
std::string ParseFails(std::string_view line, ErrorCode code) {
  core::Result<core::Request> r = ParseRequestLine(line);
  EXPECT_FALSE(r.ok()) << line;
  if (r.ok()) return "";
  EXPECT_EQ(r.error().code, code) << line << "\n -> " << r.error().message;
  return r.error().message;
}

// ------------------------------------------------------------------------------- every op

TEST(JsonCodecParseTest, SetWithEveryField) {
  const auto s = ParseOk<core::SetRequest>(
      R"({"op":"set","parent":"world","child":"base","stamp":1.5,"static":false,)"
      R"("translation":{"x":1,"y":-2,"z":3.25},"rotation":{"w":0.5,"x":0.5,"y":0.5,"z":0.5}})");
  EXPECT_EQ(s.parent, "world");
  EXPECT_EQ(s.child, "base");
  EXPECT_EQ(core::ToNanoseconds(s.stamp), 1'500'000'000);
  EXPECT_FALSE(s.is_static);
  EXPECT_EQ(s.p_PoCo_P, Eigen::Vector3d(1, -2, 3.25));
  EXPECT_EQ(s.q_PC, (core::QuaternionWxyz{0.5, 0.5, 0.5, 0.5}));
  EXPECT_EQ(s.authority, "");
}

TEST(JsonCodecParseTest, SetDefaultsAreStampZeroDynamicIdentity) {
  const auto s = ParseOk<core::SetRequest>(R"({"op":"set","parent":"a","child":"b"})");
  EXPECT_EQ(s.stamp, core::kTimeZero);
  EXPECT_FALSE(s.is_static);
  EXPECT_EQ(s.p_PoCo_P, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.q_PC, (core::QuaternionWxyz{1, 0, 0, 0}));
  EXPECT_TRUE(ParseOk<core::SetRequest>(R"({"op":"set","parent":"a","child":"b","static":true})").is_static);
}

TEST(JsonCodecParseTest, SetPassesRawQuaternionThroughForExecuteToValidate) {
  // Not unit, even zero: the codec only reads; Execute() normalises or rejects.
  EXPECT_EQ(ParseOk<core::SetRequest>(
                R"({"op":"set","parent":"a","child":"b","rotation":{"w":0,"x":0,"y":0,"z":0}})")
                .q_PC,
            (core::QuaternionWxyz{0, 0, 0, 0}));
}

TEST(JsonCodecParseTest, SimpleLookup) {
  const auto l = ParseOk<core::LookupRequest>(R"({"op":"lookup","target":"world","source":"base","time":1.25})");
  EXPECT_EQ(l.query.target, "world");
  EXPECT_EQ(l.query.source, "base");
  EXPECT_EQ(core::ToNanoseconds(l.query.time), 1'250'000'000);
  EXPECT_FALSE(l.query.time_travel.has_value());
}

TEST(JsonCodecParseTest, LookupWithoutTimeMeansLatest) {
  EXPECT_EQ(ParseOk<core::LookupRequest>(R"({"op":"lookup","target":"a","source":"b"})").query.time, core::kTimeZero);
  EXPECT_EQ(ParseOk<core::LookupRequest>(R"({"op":"lookup","target":"a","source":"b","time":0})").query.time,
            core::kTimeZero);
}

TEST(JsonCodecParseTest, TimeTravelLookup) {
  const auto l = ParseOk<core::LookupRequest>(
      R"({"op":"lookup","target":"a","target_time":5,"source":"b","source_time":3,"fixed":"world"})");
  EXPECT_EQ(core::ToNanoseconds(l.query.time), 5'000'000'000);
  ASSERT_TRUE(l.query.time_travel.has_value());
  EXPECT_EQ(core::ToNanoseconds(l.query.time_travel->source_time), 3'000'000'000);
  EXPECT_EQ(l.query.time_travel->fixed, "world");
}

TEST(JsonCodecParseTest, TimeTravelTimesDefaultToLatest) {
  const auto l = ParseOk<core::LookupRequest>(R"({"op":"lookup","target":"a","source":"b","fixed":"w"})");
  ASSERT_TRUE(l.query.time_travel.has_value());
  EXPECT_EQ(l.query.time, core::kTimeZero);
  EXPECT_EQ(l.query.time_travel->source_time, core::kTimeZero);
}

TEST(JsonCodecParseTest, TimeTravelRules) {
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","source":"b","source_time":3})", ErrorCode::kParse),
              HasSubstr("missing field \"fixed\""));
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","source":"b","time":1,"fixed":"w"})", ErrorCode::kParse),
              HasSubstr("\"time\" cannot be combined"));
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","source":"b","fixed":7})", ErrorCode::kParse),
              HasSubstr("field \"fixed\" must be a string, got number"));
}

TEST(JsonCodecParseTest, CanTransformBothForms) {
  const auto c = ParseOk<core::CanTransformRequest>(R"({"op":"can_transform","target":"w","source":"b","time":0})");
  EXPECT_EQ(c.query.target, "w");
  EXPECT_FALSE(c.query.time_travel.has_value());
  const auto t = ParseOk<core::CanTransformRequest>(
      R"({"op":"can_transform","target":"a","target_time":2,"source":"b","source_time":1,"fixed":"w"})");
  EXPECT_TRUE(t.query.time_travel.has_value());
}

TEST(JsonCodecParseTest, TransformPoint) {
  const auto t = ParseOk<core::TransformPointRequest>(
      R"({"op":"transform_point","target":"world","source":"base","time":0,"point":{"x":1,"y":0,"z":-0.5}})");
  EXPECT_EQ(t.query.target, "world");
  ASSERT_TRUE(std::holds_alternative<Eigen::Vector3d>(t.input));
  EXPECT_EQ(std::get<Eigen::Vector3d>(t.input), Eigen::Vector3d(1, 0, -0.5));
}

TEST(JsonCodecParseTest, TransformPose) {
  const auto t = ParseOk<core::TransformPointRequest>(
      R"({"op":"transform_pose","target":"w","source":"b","pose":{"position":{"x":1,"y":2,"z":3},)"
      R"("orientation":{"w":1,"x":0,"y":0,"z":0}}})");
  ASSERT_TRUE(std::holds_alternative<core::PoseInput>(t.input));
  const auto& pose = std::get<core::PoseInput>(t.input);
  EXPECT_EQ(pose.position, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(pose.orientation, (core::QuaternionWxyz{1, 0, 0, 0}));
  EXPECT_EQ(core::OpName(core::Request(t)), "transform_pose");
}

TEST(JsonCodecParseTest, TransformPointNeedsItsInput) {
  EXPECT_THAT(ParseFails(R"({"op":"transform_point","target":"w","source":"b"})", ErrorCode::kParse),
              HasSubstr("missing field \"point\""));
  EXPECT_THAT(ParseFails(R"({"op":"transform_point","target":"w","source":"b","point":{"x":1,"y":2}})",
                         ErrorCode::kParse),
              HasSubstr("missing field \"point.z\""));
  EXPECT_THAT(ParseFails(R"({"op":"transform_pose","target":"w","source":"b","pose":{"position":{"x":1,"y":2,"z":3}}})",
                         ErrorCode::kParse),
              HasSubstr("missing field \"pose.orientation\""));
  EXPECT_THAT(ParseFails(R"({"op":"transform_point","target":"w","source":"b","point":{"x":1,"y":2,"z":3},)"
                         R"("pose":{}})",
                         ErrorCode::kParse),
              HasSubstr("unknown field \"pose\" in transform_point request"));
}

TEST(JsonCodecParseTest, Frames) {
  ParseOk<core::FramesRequest>(R"({"op":"frames"})");
  EXPECT_THAT(ParseFails(R"({"op":"frames","target":"a"})", ErrorCode::kParse),
              HasSubstr("unknown field \"target\" in frames request"));
}

TEST(JsonCodecParseTest, ConvertFromEveryRepresentation) {
  {
    const auto c = ParseOk<core::ConvertRequest>(
        R"({"op":"convert","from":{"quaternion":{"w":1,"x":0,"y":0,"z":0}},"to":"matrix"})");
    EXPECT_EQ(core::KindOf(c.from), core::RotationKind::kQuaternion);
    EXPECT_EQ(c.to, core::RotationKind::kMatrix);
    EXPECT_FALSE(c.degrees);
    EXPECT_EQ(c.sequence, "");
  }
  {
    const auto c = ParseOk<core::ConvertRequest>(
        R"({"op":"convert","from":{"matrix":[[1,0,0],[0,0,-1],[0,1,0]]},"to":"quaternion"})");
    const auto& m = std::get<core::MatrixRep>(c.from);
    EXPECT_EQ(m.rows[1][2], -1);
    EXPECT_EQ(m.rows[2][1], 1);
  }
  {
    const auto c = ParseOk<core::ConvertRequest>(
        R"({"op":"convert","from":{"euler":{"sequence":"xyz","angles":[10,20,30],"degrees":true}},)"
        R"("to":"euler","sequence":"ZYX","degrees":true})");
    const auto& e = std::get<core::EulerRep>(c.from);
    EXPECT_EQ(e.sequence, "xyz");
    EXPECT_EQ(e.angles, (std::array<double, 3>{10, 20, 30}));
    EXPECT_TRUE(e.degrees);
    EXPECT_EQ(c.to, core::RotationKind::kEuler);
    EXPECT_EQ(c.sequence, "ZYX");
    EXPECT_TRUE(c.degrees);
  }
  {
    const auto c = ParseOk<core::ConvertRequest>(
        R"({"op":"convert","from":{"rpy":{"roll":0.1,"pitch":0.2,"yaw":0.3}},"to":"rpy"})");
    const auto& r = std::get<core::RpyRep>(c.from);
    EXPECT_EQ(r.roll, 0.1);
    EXPECT_EQ(r.pitch, 0.2);
    EXPECT_EQ(r.yaw, 0.3);
    EXPECT_FALSE(r.degrees);
  }
  {
    const auto c = ParseOk<core::ConvertRequest>(
        R"({"op":"convert","from":{"axis_angle":{"axis":[0,0,2],"angle":90,"degrees":true}},"to":"axis_angle"})");
    const auto& a = std::get<core::AxisAngleRep>(c.from);
    EXPECT_EQ(a.axis, Eigen::Vector3d(0, 0, 2));
    EXPECT_EQ(a.angle, 90);
    EXPECT_TRUE(a.degrees);
  }
  {
    const auto c = ParseOk<core::ConvertRequest>(
        R"({"op":"convert","from":{"rotation_vector":[0,0,1.5]},"to":"rotation_vector"})");
    EXPECT_EQ(std::get<core::RotationVectorRep>(c.from).rotation_vector, Eigen::Vector3d(0, 0, 1.5));
  }
}

TEST(JsonCodecParseTest, ConvertToEveryName) {
  for (const char* name : {"quaternion", "matrix", "euler", "rpy", "axis_angle", "rotation_vector"}) {
    const std::string line =
        std::string(R"({"op":"convert","from":{"rotation_vector":[0,0,0]},"to":")") + name + "\"}";
    EXPECT_EQ(core::ToString(ParseOk<core::ConvertRequest>(line).to), name);
  }
}

TEST(JsonCodecParseTest, ConvertGrammarErrors) {
  EXPECT_THAT(ParseFails(R"({"op":"convert","to":"matrix"})", ErrorCode::kParse), HasSubstr("missing field \"from\""));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"rotation_vector":[0,0,0]}})", ErrorCode::kParse),
              HasSubstr("missing field \"to\""));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"quat"})", ErrorCode::kParse),
              HasSubstr("field \"to\" must be one of"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"quat":{"w":1}},"to":"matrix"})", ErrorCode::kParse),
              HasSubstr("unknown representation \"quat\""));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{},"to":"matrix"})", ErrorCode::kParse),
              HasSubstr("exactly one representation"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"rotation_vector":[0,0,0],"rpy":{"roll":0,"pitch":0,"yaw":0}},)"
                         R"("to":"matrix"})",
                         ErrorCode::kParse),
              HasSubstr("got 2"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":[1,0,0,0],"to":"matrix"})", ErrorCode::kParse),
              HasSubstr("field \"from\" must be an object"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"matrix":[[1,0,0],[0,1,0]]},"to":"rpy"})", ErrorCode::kParse),
              HasSubstr("\"from.matrix\" must hold exactly 3 rows, got 2"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"matrix":[[1,0,0],[0,1],[0,0,1]]},"to":"rpy"})", ErrorCode::kParse),
              HasSubstr("\"from.matrix[1]\" must hold exactly 3 numbers, got 2"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"matrix":[[1,0,0],[0,1,"0"],[0,0,1]]},"to":"rpy"})",
                         ErrorCode::kParse),
              HasSubstr("\"from.matrix[1][2]\" must be a number, got string"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"euler":{"angles":[1,2,3]}},"to":"rpy"})", ErrorCode::kParse),
              HasSubstr("missing field \"from.euler.sequence\""));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"euler":{"sequence":"ZYX","angles":[1,2]}},"to":"rpy"})",
                         ErrorCode::kParse),
              HasSubstr("\"from.euler.angles\" must hold exactly 3 numbers, got 2"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"rpy":{"roll":0,"pitch":0,"yaw":0,"degree":true}},"to":"rpy"})",
                         ErrorCode::kParse),
              HasSubstr("unknown field \"from.rpy.degree\""));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"rpy":{"roll":0,"pitch":0,"yaw":0,"degrees":1}},"to":"rpy"})",
                         ErrorCode::kParse),
              HasSubstr("\"from.rpy.degrees\" must be a boolean"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"axis_angle":{"axis":[0,0,1]}},"to":"rpy"})", ErrorCode::kParse),
              HasSubstr("missing field \"from.axis_angle.angle\""));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"rotation_vector":{"x":0}},"to":"rpy"})", ErrorCode::kParse),
              HasSubstr("\"from.rotation_vector\" must be an array of 3 numbers, got object"));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"quaternion":{"w":1,"x":0,"y":0}},"to":"rpy"})", ErrorCode::kParse),
              HasSubstr("missing field \"from.quaternion.z\""));
  EXPECT_THAT(ParseFails(R"({"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"euler","sequence":5})",
                         ErrorCode::kParse),
              HasSubstr("field \"sequence\" must be a string, got number"));
}

TEST(JsonCodecParseTest, ConvertValueChecksAreLeftToExecute) {
  // A sequence that is not one of the 24, a missing sequence for euler, a sequence for another
  // target: well-formed lines; Execute() reports them (kInvalidArgument) for every transport.
  ParseOk<core::ConvertRequest>(R"({"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"euler","sequence":"ZZZ"})");
  ParseOk<core::ConvertRequest>(R"({"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"euler"})");
  ParseOk<core::ConvertRequest>(R"({"op":"convert","from":{"rotation_vector":[0,0,0]},"to":"rpy","sequence":"ZYX"})");
}

// ------------------------------------------------------------------------------- malformed lines

TEST(JsonCodecParseTest, AlgebraOpsWithEveryField) {
  {
    const auto c = ParseOk<core::ComposeRequest>(
        R"({"op":"compose","rotations":[{"rpy":{"roll":0,"pitch":0,"yaw":90,"degrees":true}},)"
        R"({"rotation_vector":[0,0,1]}],"to":"euler","sequence":"zxz","degrees":true})");
    ASSERT_EQ(c.rotations.size(), 2u);
    EXPECT_EQ(core::KindOf(c.rotations[0]), core::RotationKind::kRpy);
    EXPECT_EQ(core::KindOf(c.rotations[1]), core::RotationKind::kRotationVector);
    EXPECT_EQ(c.output.to, core::RotationKind::kEuler);
    EXPECT_EQ(c.output.sequence, "zxz");
    EXPECT_TRUE(c.output.degrees);
  }
  {
    const auto c = ParseOk<core::ComposePosesRequest>(
        R"({"op":"compose","poses":[{"translation":{"x":1,"y":2,"z":3},"rotation":{"quaternion":{"w":1,"x":0,"y":0,"z":0}}}]})");
    ASSERT_EQ(c.poses.size(), 1u);
    EXPECT_EQ(c.poses[0].translation, Eigen::Vector3d(1, 2, 3));
    EXPECT_EQ(c.output.to, core::RotationKind::kQuaternion);  // the default output
  }
  {
    const auto c = ParseOk<core::InverseRequest>(R"({"op":"inverse","rotation":{"rotation_vector":[0,0,1]},"to":"matrix"})");
    EXPECT_EQ(c.output.to, core::RotationKind::kMatrix);
    const auto p = ParseOk<core::InversePoseRequest>(
        R"({"op":"inverse","pose":{"translation":{"x":0,"y":0,"z":-1},"rotation":{"rotation_vector":[0,0,1]}}})");
    EXPECT_EQ(p.pose.translation.z(), -1);
  }
  {
    const auto c = ParseOk<core::ApplyRequest>(
        R"({"op":"apply","rotation":{"axis_angle":{"axis":[0,0,1],"angle":90,"degrees":true}},"vectors":[[1,0,0],[0,2,0]]})");
    ASSERT_EQ(c.vectors.size(), 2u);
    EXPECT_EQ(c.vectors[1], Eigen::Vector3d(0, 2, 0));
  }
  {
    const auto c = ParseOk<core::SlerpRequest>(
        R"({"op":"slerp","a":{"rpy":{"roll":0,"pitch":0,"yaw":0}},"b":{"rotation_vector":[0,0,1]},"t":[0,0.5,1]})");
    EXPECT_EQ(c.t, (std::vector<double>{0, 0.5, 1}));
  }
  {
    const auto c = ParseOk<core::MeanRequest>(
        R"({"op":"mean","rotations":[{"rotation_vector":[0,0,0.1]},{"rotation_vector":[0,0,0.3]}]})");
    EXPECT_FALSE(c.weights.has_value());  // absent: all 1
    const auto w = ParseOk<core::MeanRequest>(
        R"({"op":"mean","rotations":[{"rotation_vector":[0,0,0.1]}],"weights":[2]})");
    ASSERT_TRUE(w.weights.has_value());
    EXPECT_EQ(*w.weights, std::vector<double>{2});
  }
  {
    const auto c = ParseOk<core::InterpolateRequest>(
        R"({"op":"interpolate","a":{"translation":{"x":0,"y":0,"z":0},"rotation":{"rotation_vector":[0,0,0]}},)"
        R"("b":{"translation":{"x":2,"y":0,"z":0},"rotation":{"rotation_vector":[0,0,1]}},"t":[0.25]})");
    EXPECT_EQ(c.b.translation.x(), 2);
    EXPECT_EQ(c.t, std::vector<double>{0.25});
  }
  ParseOk<core::AngleRequest>(R"({"op":"angle","a":{"rotation_vector":[0,0,0]},"b":{"rotation_vector":[0,0,1]}})");
}

TEST(JsonCodecParseTest, AlgebraGrammarErrorsNameTheField) {
  EXPECT_THAT(ParseFails(R"({"op":"compose"})", ErrorCode::kParse),
              HasSubstr(R"(compose needs exactly one of "rotations" (rotations) or "poses" (poses))"));
  EXPECT_THAT(ParseFails(R"({"op":"compose","rotations":[],"poses":[]})", ErrorCode::kParse),
              HasSubstr("needs exactly one of"));
  EXPECT_THAT(ParseFails(R"({"op":"inverse"})", ErrorCode::kParse), HasSubstr("inverse needs exactly one of"));
  EXPECT_THAT(ParseFails(R"({"op":"slerp","a":{"rotation_vector":[0,0,0]},"b":{"rotation_vector":[0,0,0]},"t":0.5})",
                         ErrorCode::kParse),
              HasSubstr("\"t\""));
  EXPECT_THAT(ParseFails(R"({"op":"apply","rotation":{"rotation_vector":[0,0,0]},"vectors":[[1,2]]})", ErrorCode::kParse),
              HasSubstr("vectors[0]"));
  EXPECT_THAT(ParseFails(R"({"op":"angle","a":{"rotation_vector":[0,0,0]},"b":{"rotation_vector":[0,0,0]},"to":"matrix"})",
                         ErrorCode::kParse),
              HasSubstr("\"to\""));  // angle has no output representation
  EXPECT_THAT(ParseFails(R"({"op":"mean","rotations":[{"rotation_vector":[0,0,0]},{"spin":1}]})", ErrorCode::kParse),
              HasSubstr("rotations[1]"));
  EXPECT_THAT(ParseFails(R"({"op":"interpolate","a":{"translation":{"x":0,"y":0,"z":0}},"b":{},"t":[0]})", ErrorCode::kParse),
              HasSubstr("rotation"));
}

TEST(JsonCodecParseTest, BlankLinesAreParseErrors) {
  EXPECT_THAT(ParseFails("", ErrorCode::kParse), HasSubstr("empty line"));
  EXPECT_THAT(ParseFails("   \t", ErrorCode::kParse), HasSubstr("empty line"));
  EXPECT_THAT(ParseFails("\r", ErrorCode::kParse), HasSubstr("empty line"));
}

TEST(JsonCodecParseTest, TrailingCarriageReturnIsIgnored) { ParseOk<core::FramesRequest>("{\"op\":\"frames\"}\r"); }

TEST(JsonCodecParseTest, NotJson) {
  EXPECT_THAT(ParseFails("this line is not JSON", ErrorCode::kParse), HasSubstr("not valid JSON"));
  EXPECT_THAT(ParseFails(R"({"op":"frames")", ErrorCode::kParse), HasSubstr("not valid JSON"));
  EXPECT_THAT(ParseFails(R"({"op":"frames"} {"op":"frames"})", ErrorCode::kParse), HasSubstr("not valid JSON"));
  EXPECT_THAT(ParseFails(R"({'op':'frames'})", ErrorCode::kParse), HasSubstr("not valid JSON"));
}

TEST(JsonCodecParseTest, NonFiniteAndOverflowingNumbersAreRejected) {
  // JSON has no NaN or Infinity; the parser rejects the literals and overflowing numbers.
  ParseFails(R"({"op":"lookup","target":"a","source":"b","time":NaN})", ErrorCode::kParse);
  ParseFails(R"({"op":"lookup","target":"a","source":"b","time":Infinity})", ErrorCode::kParse);
  ParseFails(R"({"op":"lookup","target":"a","source":"b","time":-inf})", ErrorCode::kParse);
  ParseFails(R"({"op":"lookup","target":"a","source":"b","time":1e400})", ErrorCode::kParse);
  ParseFails(R"({"op":"convert","from":{"rotation_vector":[0,0,1e999]},"to":"rpy"})", ErrorCode::kParse);
}

TEST(JsonCodecParseTest, HugeButFiniteNumbers) {
  // Finite: parsed; a time beyond int64 nanoseconds is out of its domain.
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","source":"b","time":1e300})", ErrorCode::kInvalidArgument),
              HasSubstr("field \"time\" is out of range"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","stamp":-1e10})", ErrorCode::kInvalidArgument),
              HasSubstr("field \"stamp\" is out of range"));
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","source":"b","target_time":1e19,"fixed":"w"})",
                         ErrorCode::kInvalidArgument),
              HasSubstr("field \"target_time\" is out of range"));
  EXPECT_EQ(ParseOk<core::SetRequest>(R"({"op":"set","parent":"a","child":"b","translation":{"x":1e308,"y":0,"z":0}})")
                .p_PoCo_P.x(),
            1e308);
  // 9.2e9 s (year 2261) is the last representable second range we accept.
  ParseOk<core::LookupRequest>(R"({"op":"lookup","target":"a","source":"b","time":9.2e9})");
}

TEST(JsonCodecParseTest, IntegersAndLargeIntegersAreNumbers) {
  EXPECT_EQ(ParseOk<core::SetRequest>(R"({"op":"set","parent":"a","child":"b","stamp":3})").stamp,
            core::FromSeconds(3));
  EXPECT_EQ(ParseOk<core::SetRequest>(
                R"({"op":"set","parent":"a","child":"b","translation":{"x":18446744073709551615,"y":-9223372036854775808,"z":0}})")
                .p_PoCo_P.x(),
            18446744073709551615.0);
}

TEST(JsonCodecParseTest, NotAnObject) {
  EXPECT_THAT(ParseFails("[1,2]", ErrorCode::kParse), HasSubstr("must be a JSON object, got array"));
  EXPECT_THAT(ParseFails("42", ErrorCode::kParse), HasSubstr("got number"));
  EXPECT_THAT(ParseFails("\"frames\"", ErrorCode::kParse), HasSubstr("got string"));
  EXPECT_THAT(ParseFails("null", ErrorCode::kParse), HasSubstr("got null"));
}

TEST(JsonCodecParseTest, OpErrors) {
  EXPECT_THAT(ParseFails("{}", ErrorCode::kParse), HasSubstr("missing field \"op\""));
  EXPECT_THAT(ParseFails(R"({"target":"a"})", ErrorCode::kParse), HasSubstr("missing field \"op\""));
  EXPECT_THAT(ParseFails(R"({"op":3})", ErrorCode::kParse), HasSubstr("field \"op\" must be a string, got number"));
  EXPECT_THAT(ParseFails(R"({"op":"lookpu","target":"a"})", ErrorCode::kParse), HasSubstr("unknown op \"lookpu\""));
  EXPECT_THAT(ParseFails(R"({"op":"LOOKUP","target":"a","source":"b"})", ErrorCode::kParse),
              HasSubstr("unknown op \"LOOKUP\""));
}

TEST(JsonCodecParseTest, MissingFieldsAreNamed) {
  EXPECT_THAT(ParseFails(R"({"op":"set","child":"b"})", ErrorCode::kParse),
              HasSubstr("missing field \"parent\" in set request"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a"})", ErrorCode::kParse), HasSubstr("missing field \"child\""));
  EXPECT_THAT(ParseFails(R"({"op":"lookup","source":"b"})", ErrorCode::kParse), HasSubstr("missing field \"target\""));
  EXPECT_THAT(ParseFails(R"({"op":"can_transform","target":"b"})", ErrorCode::kParse),
              HasSubstr("missing field \"source\""));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","rotation":{"w":1,"x":0,"y":0}})", ErrorCode::kParse),
              HasSubstr("missing field \"rotation.z\""));
}

TEST(JsonCodecParseTest, WrongTypesAreNamed) {
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":1,"child":"b"})", ErrorCode::kParse),
              HasSubstr("field \"parent\" must be a string, got number"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","stamp":"1.5"})", ErrorCode::kParse),
              HasSubstr("field \"stamp\" must be a number, got string"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","static":1})", ErrorCode::kParse),
              HasSubstr("field \"static\" must be a boolean (true or false), got number"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","static":"true"})", ErrorCode::kParse),
              HasSubstr("got string"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","translation":[1,2,3]})", ErrorCode::kParse),
              HasSubstr("field \"translation\" must be an object, got array"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","translation":{"x":null,"y":0,"z":0}})",
                         ErrorCode::kParse),
              HasSubstr("field \"translation.x\" must be a number, got null"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","rotation":{"w":true,"x":0,"y":0,"z":0}})",
                         ErrorCode::kParse),
              HasSubstr("field \"rotation.w\" must be a number, got boolean"));
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","source":"b","time":null})", ErrorCode::kParse),
              HasSubstr("field \"time\" must be a number, got null"));
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":["a"],"source":"b"})", ErrorCode::kParse),
              HasSubstr("field \"target\" must be a string, got array"));
}

TEST(JsonCodecParseTest, UnknownFieldsAreRejectedByName) {
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","source":"b","tme":1})", ErrorCode::kParse),
              HasSubstr("unknown field \"tme\" in lookup request"));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","translation":{"x":0,"y":0,"z":0,"w":0}})",
                         ErrorCode::kParse),
              HasSubstr("unknown field \"translation.w\""));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","is_static":true})", ErrorCode::kParse),
              HasSubstr("unknown field \"is_static\""));
  // "time" in a set (whose time is "stamp") is unknown, not silently ignored.
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","time":1})", ErrorCode::kParse),
              HasSubstr("unknown field \"time\" in set request"));
}

TEST(JsonCodecParseTest, DuplicateFieldsAreRejected) {
  EXPECT_THAT(ParseFails(R"({"op":"lookup","target":"a","target":"b","source":"c"})", ErrorCode::kParse),
              HasSubstr("duplicate field \"target\""));
  EXPECT_THAT(ParseFails(R"({"op":"set","parent":"a","child":"b","translation":{"x":0,"x":1,"y":0,"z":0}})",
                         ErrorCode::kParse),
              HasSubstr("duplicate field \"x\""));
  // The same name in different objects is fine.
  ParseOk<core::SetRequest>(
      R"({"op":"set","parent":"a","child":"b","translation":{"x":0,"y":0,"z":0},"rotation":{"w":1,"x":0,"y":0,"z":0}})");
}

TEST(JsonCodecParseTest, FrameNamesAreLeftToTheGraph) {
  // Empty, slash-prefixed or spaced names are well-formed strings; FrameGraph rejects them with
  // tf2's texts (kInvalidArgument), for every transport alike.
  ParseOk<core::LookupRequest>(R"({"op":"lookup","target":"","source":"/b"})");
  ParseOk<core::SetRequest>(R"({"op":"set","parent":"a b","child":"\u00e9"})");
}

// ------------------------------------------------------------------------------- ids

TEST(JsonCodecIdTest, IdIsKeptAsJsonText) {
  EXPECT_EQ(ParseLine(R"({"op":"frames","id":7})").id, "7");
  EXPECT_EQ(ParseLine(R"({"id":"req-1","op":"frames"})").id, "\"req-1\"");
  EXPECT_EQ(ParseLine(R"({"op":"frames","id":-2.5})").id, "-2.5");
  EXPECT_FALSE(ParseLine(R"({"op":"frames"})").id.has_value());
}

// Issue 11 §5: 123456789012345678901234567890 came back as 1.2345678901234568e+29. An id is
// echoed exactly as the request spelled it, whatever the parser makes of its value.
TEST(JsonCodecIdTest, IdIsEchoedByteForByte) {
  for (const char* id : {"123456789012345678901234567890", "-123456789012345678901234567890", "18446744073709551616",
                         "1.50", "1E2", "-0", "0.1000000000000000055511151231257827", "1e-400", "\"\\u0041\\n\"",
                         "\"caméra\"", "\"\"", "7"}) {
    const std::string line = std::string(R"({"op":"frames","id":)") + id + "}";
    const ParsedLine p = ParseLine(line);
    ASSERT_TRUE(p.request.ok()) << line;
    EXPECT_EQ(p.id, id);
    EXPECT_EQ(FormatReply(core::FramesReply{}, p.id), std::string(R"({"ok":true,"id":)") + id + R"(,"frames":[]})");
  }
  // Wherever the id sits, with spaces around it, and after members holding its own text.
  const ParsedLine nested =
      ParseLine(R"(  { "note" : {"id":1,"x":"\",\"id\":2"} , "op":"frames" , "id" : 123456789012345678901234567890 } )");
  EXPECT_EQ(nested.request.error().message, "unknown field \"note\" in frames request");
  EXPECT_EQ(nested.id, "123456789012345678901234567890");
  EXPECT_EQ(ParseLine(R"(  { "op" : "frames" , "id" : 123456789012345678901234567890 } )").id,
            "123456789012345678901234567890");
  EXPECT_EQ(ParseLine(R"({"op":"frames","\u0069d":1.250})").id, "1.250");  // an escaped key
  EXPECT_EQ(ParseLine(R"({"id":["x"],"op":"frames"})").id, std::nullopt);   // not a string or number
  // And on an error reply.
  const ParsedLine bad = ParseLine(R"({"op":"lookup","target":"a","id":99999999999999999999})");
  ASSERT_FALSE(bad.request.ok());
  EXPECT_EQ(FormatReply(bad.request.error(), bad.id),
            R"({"ok":false,"id":99999999999999999999,"error":{"code":"PARSE","message":"missing field \"source\" in lookup request"}})");
}

TEST(JsonCodecIdTest, IdIsKeptWhenTheRequestFails) {
  const ParsedLine p = ParseLine(R"({"op":"lookup","id":9,"target":"a"})");
  EXPECT_FALSE(p.request.ok());
  EXPECT_EQ(p.id, "9");
  const ParsedLine q = ParseLine(R"({"op":"nope","id":"x"})");
  EXPECT_FALSE(q.request.ok());
  EXPECT_EQ(q.id, "\"x\"");
}

TEST(JsonCodecIdTest, IdMustBeAStringOrANumber) {
  for (const char* line : {R"({"op":"frames","id":null})", R"({"op":"frames","id":true})", R"({"op":"frames","id":[1]})",
                           R"({"op":"frames","id":{"a":1}})"}) {
    const ParsedLine p = ParseLine(line);
    ASSERT_FALSE(p.request.ok()) << line;
    EXPECT_EQ(p.request.error().code, ErrorCode::kParse);
    EXPECT_THAT(p.request.error().message, HasSubstr("field \"id\" must be a string or a number"));
    EXPECT_FALSE(p.id.has_value());
  }
}

// ------------------------------------------------------------------------------- formatting

TEST(JsonCodecFormatTest, Set) { EXPECT_EQ(FormatReply(core::SetReply{}), R"({"ok":true})"); }

TEST(JsonCodecFormatTest, Lookup) {
  core::LookupReply r;
  r.transform.stamp = core::FromSeconds(2);
  r.transform.X_target_source = core::RigidTransform(core::Rotation(), Eigen::Vector3d(1, 2, -3));
  EXPECT_EQ(FormatReply(r),
            R"({"ok":true,"stamp":2.0,"translation":{"x":1.0,"y":2.0,"z":-3.0},"rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}})");
}

TEST(JsonCodecFormatTest, DoublesRoundTripExactly) {
  core::LookupReply r;
  r.transform.stamp = core::FromNanoseconds(1'250'000'000);
  r.transform.X_target_source = core::RigidTransform(core::Rotation(), Eigen::Vector3d(0.1, 1.0 / 3.0, -0.0));
  // Shortest round-trip form: 0.1 stays 0.1, 1/3 keeps all 17 digits, -0 prints as 0.
  EXPECT_EQ(FormatReply(r), R"({"ok":true,"stamp":1.25,"translation":{"x":0.1,"y":0.3333333333333333,"z":0.0},)"
                            R"("rotation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}})");
  // A stamp in nanoseconds prints as the nearest double of ns / 1e9.
  r.transform.stamp = core::FromNanoseconds(1'700'000'000'123'456'789);
  EXPECT_THAT(FormatReply(r), HasSubstr(R"("stamp":1700000000.1234567)"));
}

TEST(JsonCodecFormatTest, CanTransform) {
  EXPECT_EQ(FormatReply(core::CanTransformReply{}), R"({"ok":true,"possible":true})");
  core::CanTransformReply no;
  no.reason = core::Error{ErrorCode::kLookup, "\"nope\" passed to lookupTransform argument source_frame does not exist. ",
                          core::ExtrapolationKind::kNone};
  EXPECT_EQ(FormatReply(no),
            R"({"ok":true,"possible":false,"reason":"\"nope\" passed to lookupTransform argument source_frame does not exist. ",)"
            R"("reason_code":"LOOKUP"})");
  no.reason = core::Error{ErrorCode::kExtrapolation, "future!", core::ExtrapolationKind::kFuture};
  EXPECT_EQ(FormatReply(no),
            R"({"ok":true,"possible":false,"reason":"future!","reason_code":"EXTRAPOLATION","reason_detail":"future"})");
}

TEST(JsonCodecFormatTest, TransformPointAndPose) {
  core::TransformPointReply p;
  p.stamp = core::FromSeconds(0.5);
  p.output = Eigen::Vector3d(11, 18, 27);
  EXPECT_EQ(FormatReply(p), R"({"ok":true,"stamp":0.5,"point":{"x":11.0,"y":18.0,"z":27.0}})");
  p.output = core::PoseOutput{Eigen::Vector3d(1, 2, 3), core::Rotation()};
  EXPECT_EQ(FormatReply(p), R"({"ok":true,"stamp":0.5,"pose":{"position":{"x":1.0,"y":2.0,"z":3.0},)"
                            R"("orientation":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}})");
}

TEST(JsonCodecFormatTest, Frames) {
  core::FramesReply f;
  EXPECT_EQ(FormatReply(f), R"({"ok":true,"frames":[]})");
  core::FrameInfo base;
  base.name = "base";
  base.parent = "world";
  base.latest_stamp = core::FromSeconds(3);
  core::FrameInfo laser;
  laser.name = "laser";
  laser.parent = "base";
  laser.is_static = true;
  core::FrameInfo orphan;
  orphan.name = "orphan";
  f.frames = {base, laser, orphan};
  EXPECT_EQ(FormatReply(f), R"({"ok":true,"frames":[)"
                            R"({"name":"base","parent":"world","static":false,"latest_stamp":3.0},)"
                            R"({"name":"laser","parent":"base","static":true,"latest_stamp":0.0},)"
                            R"({"name":"orphan","parent":null,"static":false,"latest_stamp":0.0}]})");
}

TEST(JsonCodecFormatTest, ConvertEveryRepresentation) {
  const auto fmt = [](core::RotationRep rep, bool lock = false) { return FormatReply(core::ConvertReply{rep, lock}); };
  EXPECT_EQ(fmt(core::QuaternionRep{{0.5, 0.5, 0.5, 0.5}}),
            R"({"ok":true,"result":{"quaternion":{"w":0.5,"x":0.5,"y":0.5,"z":0.5}}})");
  EXPECT_EQ(fmt(core::MatrixRep{}), R"({"ok":true,"result":{"matrix":[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]}})");
  EXPECT_EQ(fmt(core::EulerRep{"ZYX", {90, 90, 0}, true}, true),
            R"({"ok":true,"result":{"euler":{"sequence":"ZYX","angles":[90.0,90.0,0.0],"degrees":true}},"gimbal_lock":true})");
  EXPECT_EQ(fmt(core::RpyRep{0.1, 0.2, 0.3, false}),
            R"({"ok":true,"result":{"rpy":{"roll":0.1,"pitch":0.2,"yaw":0.3,"degrees":false}}})");
  EXPECT_EQ(fmt(core::AxisAngleRep{Eigen::Vector3d(0, 0, 1), 1.5, false}),
            R"({"ok":true,"result":{"axis_angle":{"axis":[0.0,0.0,1.0],"angle":1.5,"degrees":false}}})");
  EXPECT_EQ(fmt(core::RotationVectorRep{Eigen::Vector3d(0, 0, 1.5)}),
            R"({"ok":true,"result":{"rotation_vector":[0.0,0.0,1.5]}})");
}

TEST(JsonCodecFormatTest, AlgebraReplies) {
  const core::QuaternionRep identity{{1, 0, 0, 0}};
  EXPECT_EQ(FormatReply(core::AngleReply{0.75}), R"({"ok":true,"angle":0.75})");
  EXPECT_EQ(FormatReply(core::VectorsReply{{Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, -0.5, 0)}}),
            R"({"ok":true,"vectors":[[1.0,2.0,3.0],[0.0,-0.5,0.0]]})");
  // A list carries one gimbal-lock flag per item, and only when any is set.
  EXPECT_EQ(FormatReply(core::RotationListReply{{core::ConvertReply{identity, false}}}),
            R"({"ok":true,"results":[{"quaternion":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}]})");
  EXPECT_EQ(FormatReply(core::RotationListReply{{core::ConvertReply{core::RotationVectorRep{{0, 0, 1}}, false},
                                                 core::ConvertReply{core::RpyRep{0, 90, 0, true}, true}}}),
            R"({"ok":true,"results":[{"rotation_vector":[0.0,0.0,1.0]},)"
            R"({"rpy":{"roll":0.0,"pitch":90.0,"yaw":0.0,"degrees":true}}],"gimbal_lock":[false,true]})");
  // A reply's POSE has the shape a request's POSE takes, so it can be fed back in.
  const std::string kPose =
      R"({"translation":{"x":1.0,"y":-2.0,"z":3.0},"rotation":{"quaternion":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}})";
  EXPECT_EQ(FormatReply(core::PoseReply{core::PoseResult{{1, -2, 3}, core::ConvertReply{identity, false}}}),
            core::StrCat(R"({"ok":true,"pose":)", kPose, "}"));
  const auto again = ParseOk<core::InversePoseRequest>(core::StrCat(R"({"op":"inverse","pose":)", kPose, "}"));
  EXPECT_EQ(again.pose.translation, Eigen::Vector3d(1, -2, 3));
  EXPECT_EQ(FormatReply(core::PoseListReply{{core::PoseResult{{0, 0, 0}, core::ConvertReply{identity, false}},
                                             core::PoseResult{{0, 0, 0}, core::ConvertReply{core::RpyRep{0, 90, 0, true}, true}}}}),
            R"({"ok":true,"poses":[{"translation":{"x":0.0,"y":0.0,"z":0.0},"rotation":{"quaternion":{"w":1.0,"x":0.0,"y":0.0,"z":0.0}}},)"
            R"({"translation":{"x":0.0,"y":0.0,"z":0.0},"rotation":{"rpy":{"roll":0.0,"pitch":90.0,"yaw":0.0,"degrees":true}}}],)"
            R"("gimbal_lock":[false,true]})");
}

TEST(JsonCodecFormatTest, Errors) {
  EXPECT_EQ(FormatReply(core::Error{ErrorCode::kParse, "not valid JSON: x", core::ExtrapolationKind::kNone}),
            R"({"ok":false,"error":{"code":"PARSE","message":"not valid JSON: x"}})");
  EXPECT_EQ(FormatReply(core::Error{ErrorCode::kExtrapolation, "past", core::ExtrapolationKind::kPast}),
            R"({"ok":false,"error":{"code":"EXTRAPOLATION","message":"past","detail":"past"}})");
  EXPECT_EQ(FormatReply(core::Error{ErrorCode::kExtrapolation, "nd", core::ExtrapolationKind::kNoData}),
            R"({"ok":false,"error":{"code":"EXTRAPOLATION","message":"nd","detail":"no_data"}})");
  for (auto [code, name] : {std::pair{ErrorCode::kLookup, "LOOKUP"}, std::pair{ErrorCode::kConnectivity, "CONNECTIVITY"},
                            std::pair{ErrorCode::kInvalidArgument, "INVALID_ARGUMENT"}}) {
    EXPECT_EQ(FormatReply(core::Error{code, "m", core::ExtrapolationKind::kNone}),
              std::string(R"({"ok":false,"error":{"code":")") + name + R"(","message":"m"}})");
  }
}

TEST(JsonCodecFormatTest, MessagesAreEscapedAndStayOnOneLine) {
  const std::string line = FormatReply(core::Error{ErrorCode::kLookup, "a \"b\"\nc\td", core::ExtrapolationKind::kNone});
  EXPECT_EQ(line, R"({"ok":false,"error":{"code":"LOOKUP","message":"a \"b\"\nc\td"}})");
  EXPECT_EQ(line.find('\n'), std::string::npos);
  // Invalid UTF-8 (e.g. a frame name echoed in a message) is replaced, not thrown.
  const std::string bad = FormatReply(core::Error{ErrorCode::kLookup, "\xff\xfe", core::ExtrapolationKind::kNone});
  EXPECT_THAT(bad, HasSubstr("\"code\":\"LOOKUP\""));
}

TEST(JsonCodecFormatTest, IdIsEchoedAfterOk) {
  EXPECT_EQ(FormatReply(core::SetReply{}, std::string("7")), R"({"ok":true,"id":7})");
  EXPECT_EQ(FormatReply(core::SetReply{}, std::string("\"a\"")), R"({"ok":true,"id":"a"})");
  EXPECT_EQ(FormatReply(core::Error{ErrorCode::kParse, "m", core::ExtrapolationKind::kNone}, std::string("1.5")),
            R"({"ok":false,"id":1.5,"error":{"code":"PARSE","message":"m"}})");
  // Round trip through ParseLine.
  const ParsedLine p = ParseLine(R"({"op":"frames","id":"q-12"})");
  EXPECT_EQ(FormatReply(core::FramesReply{}, p.id), R"({"ok":true,"id":"q-12","frames":[]})");
  // Text that is not a JSON string or number is echoed as a string, so the line stays JSON.
  EXPECT_EQ(FormatReply(core::SetReply{}, std::string("not json")), R"({"ok":true,"id":"not json"})");
  EXPECT_EQ(FormatReply(core::SetReply{}, std::string("[1]")), R"({"ok":true,"id":"[1]"})");
  EXPECT_EQ(FormatReply(core::SetReply{}, std::string("1,\"x\":2")), R"({"ok":true,"id":"1,\"x\":2"})");
}

TEST(JsonCodecFormatTest, NonFiniteNumbersBecomeAnErrorReply) {
  core::TransformPointReply p;
  p.output = Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0);
  EXPECT_EQ(FormatReply(p, std::string("3")),
            R"({"ok":false,"id":3,"error":{"code":"INVALID_ARGUMENT","message":"the reply holds a non-finite number, which JSON cannot represent"}})");
}

TEST(JsonCodecFormatTest, ParseErrorsFormatAsOneLine) {
  const ParsedLine p = ParseLine("this line is not JSON");
  ASSERT_FALSE(p.request.ok());
  const std::string line = FormatReply(p.request.error(), p.id);
  EXPECT_THAT(line, HasSubstr(R"({"ok":false,"error":{"code":"PARSE","message":"not valid JSON: )"));
  EXPECT_EQ(line.find('\n'), std::string::npos);
}


// ------------------------------------------------------------------------------- robustness

// Every prefix of a valid request, and seeded random mutations of it, must give exactly one
// well-formed, single-line reply: a request or an error, never a crash or an exception.
TEST(JsonCodecRobustnessTest, TruncatedAndMutatedLinesAlwaysGiveOneReplyLine) {
  const std::vector<std::string> valid = {
      R"({"op":"set","parent":"world","child":"base","stamp":1.5,"static":false,"translation":{"x":0,"y":0,"z":0},"rotation":{"w":1,"x":0,"y":0,"z":0},"id":7})",
      R"({"op":"lookup","target":"a","target_time":5,"source":"a","source_time":3,"fixed":"world"})",
      R"({"op":"transform_pose","target":"w","source":"b","pose":{"position":{"x":1,"y":2,"z":3},"orientation":{"w":1,"x":0,"y":0,"z":0}}})",
      R"({"op":"convert","from":{"matrix":[[1,0,0],[0,0,-1],[0,1,0]]},"to":"euler","sequence":"ZYX","degrees":true})",
  };
  std::mt19937 rng(12345);
  const std::string alphabet = "{}[]\":,.-+eE0123456789 abcxyz\\\x01\xff";
  std::size_t lines = 0;
  const auto check = [&](const std::string& line) {
    const ParsedLine parsed = ParseLine(line);
    const std::string reply =
        parsed.request.ok() ? FormatReply(core::SetReply{}, parsed.id) : FormatReply(parsed.request.error(), parsed.id);
    ASSERT_EQ(reply.find('\n'), std::string::npos) << line;
    ASSERT_EQ(reply.rfind("{\"ok\":", 0), 0u) << line;
    ++lines;
  };
  for (const std::string& v : valid) {
    ASSERT_TRUE(ParseRequestLine(v).ok()) << v;
    for (std::size_t n = 0; n < v.size(); ++n) check(v.substr(0, n));
    for (int i = 0; i < 500; ++i) {
      std::string m = v;
      const int edits = 1 + static_cast<int>(rng() % 3);
      for (int e = 0; e < edits; ++e) {
        const std::size_t pos = rng() % m.size();
        const char c = alphabet[rng() % alphabet.size()];
        switch (rng() % 3) {
          case 0: m[pos] = c; break;
          case 1: {
            // Rebuilt by appending, not m.insert: g++ 12 at -O3 reports a false -Wrestrict in
            // std::string::insert here (GCC bug 105329; see core/str_cat.h).
            std::string out = m.substr(0, pos);
            out += c;
            out.append(m, pos, std::string::npos);
            m = std::move(out);
            break;
          }
          default: m.erase(pos, 1); break;
        }
        if (m.empty()) m.push_back('x');  // not m = "x": the same false -Wrestrict
      }
      check(m);
    }
  }
  EXPECT_GT(lines, 2000u);
}

}  // namespace
}  // namespace framegraph::client
