// The one idl⇄core mapping: every wire type round-trips (core → wire → CDR over a real loopback
// DDS writer and reader → wire → core), every discriminator the contract does not know is refused,
// and what the wire cannot carry is refused before it is built, never wrapped or cut.
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph.h"
#include "ros2_tf.h"
#include "framegraph/core/service.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::transport {
namespace {

using namespace std::chrono_literals;

// ---- a canonical text of core values, to compare what went out with what came back ----------
std::string Num(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}
std::string Str(const Eigen::Vector3d& v) { return "(" + Num(v.x()) + "," + Num(v.y()) + "," + Num(v.z()) + ")"; }
std::string Str(const core::QuaternionWxyz& q) {
  return "q(" + Num(q.w) + "," + Num(q.x) + "," + Num(q.y) + "," + Num(q.z) + ")";
}
std::string Str(const core::Rotation& R) {
  const Eigen::Quaterniond& q = R.quaternion();
  return "R(" + Num(q.w()) + "," + Num(q.x()) + "," + Num(q.y()) + "," + Num(q.z()) + ")";
}
std::string Str(core::TimePoint t) { return std::to_string(core::ToNanoseconds(t)) + "ns"; }
std::string Str(const core::TransformQuery& q) {
  std::string s = q.target + "<-" + q.source + "@" + Str(q.time);
  if (q.time_travel) s += " travel " + Str(q.time_travel->source_time) + " via " + q.time_travel->fixed;
  return s;
}
std::string Str(const core::RotationRep& rep) {
  struct V {
    std::string operator()(const core::QuaternionRep& r) const { return Str(r.q); }
    std::string operator()(const core::MatrixRep& r) const {
      std::string s = "M";
      for (const auto& row : r.rows) {
        for (double v : row) s += " " + Num(v);
      }
      return s;
    }
    std::string operator()(const core::EulerRep& r) const {
      return "E " + r.sequence + " " + Num(r.angles[0]) + " " + Num(r.angles[1]) + " " + Num(r.angles[2]) +
             (r.degrees ? " deg" : "");
    }
    std::string operator()(const core::RpyRep& r) const {
      return "RPY " + Num(r.roll) + " " + Num(r.pitch) + " " + Num(r.yaw) + (r.degrees ? " deg" : "");
    }
    std::string operator()(const core::AxisAngleRep& r) const {
      return "AA " + Str(r.axis) + " " + Num(r.angle) + (r.degrees ? " deg" : "");
    }
    std::string operator()(const core::RotationVectorRep& r) const { return "RV " + Str(r.rotation_vector); }
  };
  return std::visit(V{}, rep);
}
std::string Str(const core::RepOutput& o) {
  return " -> " + std::string(core::ToString(o.to)) + " " + o.sequence + (o.degrees ? " deg" : "");
}
std::string Str(const core::PoseRep& x) { return "X[" + Str(x.translation) + " " + Str(x.rotation) + "]"; }
std::string Str(double v) { return Num(v); }
std::string Str(const core::ConvertReply& c) { return Str(c.result) + (c.gimbal_lock ? " gimbal" : ""); }
std::string Str(const core::PoseResult& x) { return "X[" + Str(x.translation) + " " + Str(x.rotation) + "]"; }
// After every Str it uses: a template finds these overloads only if declared before it.
template <typename T>
std::string List(const std::vector<T>& items) {
  std::string s = "{";
  for (const T& item : items) s += Str(item) + ";";
  return s + "}";
}
std::string Str(const core::Error& e) {
  return std::string("error ") + std::string(core::ToString(e.code)) + " [" +
         std::string(core::ToString(e.extrapolation)) + "] " + e.message;
}
std::string Str(const core::ServiceOp& op) {
  struct V {
    std::string operator()(const core::Request& r) const { return std::visit(*this, r); }
    std::string operator()(const core::SetRequest& r) const {
      return "set " + r.parent + "->" + r.child + "@" + Str(r.stamp) + (r.is_static ? " static " : " ") +
             Str(r.p_PoCo_P) + Str(r.q_PC) + " by " + r.authority;
    }
    std::string operator()(const core::LookupRequest& r) const { return "lookup " + Str(r.query); }
    std::string operator()(const core::CanTransformRequest& r) const { return "can " + Str(r.query); }
    std::string operator()(const core::TransformPointRequest& r) const {
      if (const auto* p = std::get_if<Eigen::Vector3d>(&r.input)) return "point " + Str(r.query) + Str(*p);
      const auto& pose = std::get<core::PoseInput>(r.input);
      return "pose " + Str(r.query) + Str(pose.position) + Str(pose.orientation);
    }
    std::string operator()(const core::FramesRequest&) const { return "frames"; }
    std::string operator()(const core::ConvertRequest& r) const {
      return "convert " + Str(r.from) + " to " + std::string(core::ToString(r.to)) + " " + r.sequence +
             (r.degrees ? " deg" : "");
    }
    // The algebra's ops. Each needs its own overload: without one, the op would convert to
    // core::Request and recurse into the Request overload.
    std::string operator()(const core::ComposeRequest& r) const { return "compose " + List(r.rotations) + Str(r.output); }
    std::string operator()(const core::InverseRequest& r) const { return "inverse " + Str(r.rotation) + Str(r.output); }
    std::string operator()(const core::ApplyRequest& r) const { return "apply " + Str(r.rotation) + List(r.vectors); }
    std::string operator()(const core::SlerpRequest& r) const {
      return "slerp " + Str(r.a) + " " + Str(r.b) + List(r.t) + Str(r.output);
    }
    std::string operator()(const core::AngleRequest& r) const { return "angle " + Str(r.a) + " " + Str(r.b); }
    std::string operator()(const core::MeanRequest& r) const {
      return "mean " + List(r.rotations) + (r.weights ? " w" + List(*r.weights) : std::string(" unweighted")) +
             Str(r.output);
    }
    std::string operator()(const core::ComposePosesRequest& r) const { return "compose poses " + List(r.poses) + Str(r.output); }
    std::string operator()(const core::InversePoseRequest& r) const { return "inverse pose " + Str(r.pose) + Str(r.output); }
    std::string operator()(const core::InterpolateRequest& r) const {
      return "interpolate " + Str(r.a) + " " + Str(r.b) + List(r.t) + Str(r.output);
    }
    std::string operator()(const core::WaitOp& w) const {
      return "wait " + Str(w.query) + " " + std::to_string(w.timeout.count());
    }
    std::string operator()(const core::GraphOp&) const { return "graph"; }
    std::string operator()(const core::CreateStreamOp& c) const {
      return "create " + c.name + " " + c.target + "<-" + c.source + " " + Num(c.rate_hz);
    }
    std::string operator()(const core::DeleteStreamOp& d) const { return "delete " + d.name; }
    std::string operator()(const core::StatsOp&) const { return "stats"; }
    std::string operator()(const core::PingOp&) const { return "ping"; }
  };
  return std::visit(V{}, op);
}
std::string Str(const core::StatsSnapshot& s) {
  return s.server_id + " " + Str(s.stamp) + " " + std::to_string(s.frames) + " " + std::to_string(s.transforms_total) +
         " " + Num(s.transforms_per_s) + " " + std::to_string(s.requests_total) + " " + Num(s.requests_per_s) + " " +
         Num(s.reply_latency_p50_us) + " " + Num(s.reply_latency_p99_us) + " " + std::to_string(s.errors) + " " +
         std::to_string(s.dropped_samples) + " " + std::to_string(s.pose_streams) + " " +
         std::to_string(s.pose_failures) + " " + std::to_string(s.parked_requests) + " " + std::to_string(s.clients) +
         " " + std::to_string(s.refused_requests) + " " + std::to_string(s.dropped_replies) + " " +
         std::to_string(s.pending_waits) + " " + std::to_string(s.reply_writers);
}
std::string Str(const core::ServiceResult& result) {
  struct V {
    std::string operator()(const core::Reply& r) const { return std::visit(*this, r); }
    std::string operator()(const core::Error& e) const { return Str(e); }
    std::string operator()(const core::SetReply&) const { return "set ok"; }
    std::string operator()(const core::LookupReply& l) const {
      return "lookup " + Str(l.transform.stamp) + Str(l.transform.X_target_source.translation()) +
             Str(l.transform.X_target_source.rotation());
    }
    std::string operator()(const core::CanTransformReply& c) const {
      return c.reason ? "cannot: " + Str(*c.reason) : std::string("can");
    }
    std::string operator()(const core::TransformPointReply& p) const {
      if (const auto* v = std::get_if<Eigen::Vector3d>(&p.output)) return "point " + Str(p.stamp) + Str(*v);
      const auto& pose = std::get<core::PoseOutput>(p.output);
      return "pose " + Str(p.stamp) + Str(pose.position) + Str(pose.orientation);
    }
    std::string operator()(const core::FramesReply& f) const {
      std::string s = "frames";
      for (const auto& i : f.frames) {
        s += " [" + i.name + "<-" + i.parent + (i.is_static ? " static " : " ") + Str(i.latest_stamp) + " " +
             Str(i.oldest_stamp) + " " + std::to_string(i.sample_count) + " " + i.authority + "]";
      }
      return s;
    }
    std::string operator()(const core::ConvertReply& c) const {
      return "convert " + Str(c.result) + (c.gimbal_lock ? " gimbal" : "");
    }
    std::string operator()(const core::RotationListReply& r) const { return "rotations " + List(r.results); }
    std::string operator()(const core::VectorsReply& r) const { return "vectors " + List(r.vectors); }
    std::string operator()(const core::AngleReply& r) const { return "angle " + Num(r.angle_rad); }
    std::string operator()(const core::PoseReply& r) const { return "pose " + Str(r.pose); }
    std::string operator()(const core::PoseListReply& r) const { return "poses " + List(r.poses); }
    std::string operator()(const core::GraphResult& g) const { return "graph " + g.dot; }
    std::string operator()(const core::StatsResult& s) const { return "stats " + Str(s.stats); }
    std::string operator()(const core::StreamResult&) const { return "stream ok"; }
    std::string operator()(const core::PongResult&) const { return "pong"; }
  };
  return std::visit(V{}, result);
}

// ---- fixtures --------------------------------------------------------------------------------
core::TimePoint Ns(std::int64_t ns) { return core::FromNanoseconds(ns); }
core::TransformQuery Query(bool travel) {
  core::TransformQuery q{"map", "base_link", Ns(1'700'000'000'123'456'789), std::nullopt};
  if (travel) q.time_travel = core::TimeTravel{Ns(1'699'999'999'000'000'001), "odom"};
  return q;
}

/// One op of every kind and variant the contract has.
std::vector<core::ServiceOp> EveryOp() {
  core::SetRequest set;
  set.parent = "odom";
  set.child = "base_link";
  set.stamp = Ns(-1'700'000'000);  // negative stamps are carried (Execute refuses them by name)
  set.is_static = true;
  set.p_PoCo_P = {1.5, -2.25, 1e-300};
  set.q_PC = {0.5, -0.5, 0.5, 1e300};  // raw: the server validates
  set.authority = "unit test";
  std::vector<core::ServiceOp> ops = {
      core::Request(set),
      core::Request(core::LookupRequest{Query(false)}),
      core::Request(core::LookupRequest{Query(true)}),
      core::Request(core::CanTransformRequest{Query(true)}),
      core::Request(core::TransformPointRequest{Query(false), Eigen::Vector3d(1, 2, 3)}),
      core::Request(core::TransformPointRequest{Query(true), core::PoseInput{{4, 5, 6}, {0, 1, 0, 0}}}),
      core::Request(core::FramesRequest{}),
      core::WaitOp{Query(false), std::chrono::milliseconds(4'000'000'000LL)},
      core::GraphOp{},
      core::CreateStreamOp{"s1", "map", "base_link", 12.5},
      core::DeleteStreamOp{"s1"},
      core::StatsOp{},
      core::PingOp{},
  };
  core::MatrixRep m;
  m.rows = {{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}};
  const std::vector<core::RotationRep> reps = {
      core::QuaternionRep{{0, 0, 0, 2}}, m, core::EulerRep{"ZYX", {10, 20, 30}, true},
      core::RpyRep{0.1, 0.2, 0.3, false}, core::AxisAngleRep{{0, 0, 3}, 90, true},
      core::RotationVectorRep{{0.1, 0.2, 0.3}}};
  for (std::size_t i = 0; i < reps.size(); ++i) {
    ops.emplace_back(core::Request(core::ConvertRequest{reps[i], static_cast<core::RotationKind>(i),
                                                        i == 2 ? "xyz" : "", i % 2 == 0}));
  }
  // The algebra's ops, each with several kinds of rotation and every output form.
  const core::RepOutput to_euler{core::RotationKind::kEuler, "zxz", true};
  const core::RepOutput to_matrix{core::RotationKind::kMatrix, "", false};
  const core::PoseRep X1{{1, 2, 3}, reps[3]};
  const core::PoseRep X2{{-4, 0.5, 1e-9}, reps[1]};
  ops.emplace_back(core::Request(core::ComposeRequest{{reps[0], reps[2], reps[5]}, to_euler}));
  ops.emplace_back(core::Request(core::InverseRequest{reps[4], to_matrix}));
  ops.emplace_back(core::Request(core::ApplyRequest{reps[1], {{1, 0, 0}, {0, -2, 0.25}}}));
  ops.emplace_back(core::Request(core::SlerpRequest{reps[0], reps[3], {0, 0.25, 1}, to_euler}));
  ops.emplace_back(core::Request(core::AngleRequest{reps[2], reps[4]}));
  ops.emplace_back(core::Request(core::MeanRequest{{reps[3], reps[5]}, std::nullopt, to_matrix}));
  ops.emplace_back(core::Request(core::MeanRequest{{reps[3], reps[5]}, std::vector<double>{0.5, 2}, to_euler}));
  ops.emplace_back(core::Request(core::ComposePosesRequest{{X1, X2}, to_euler}));
  ops.emplace_back(core::Request(core::InversePoseRequest{X2, to_matrix}));
  ops.emplace_back(core::Request(core::InterpolateRequest{X1, X2, {0.5, 0.75}, to_euler}));
  return ops;
}

/// One result of every shape the contract has.
std::vector<core::ServiceResult> EveryResult() {
  core::FramesReply frames;
  frames.frames.resize(2);
  frames.frames[0] = core::FrameInfo{"base_link", "odom", false, Ns(20), Ns(10), 7, "writer 1"};
  frames.frames[1] = core::FrameInfo{"map", "", true, Ns(0), Ns(0), 1, ""};
  const core::RigidTransform X(core::Rotation::MakeUnchecked(Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5)),
                               Eigen::Vector3d(1, 2, 3));
  core::StatsSnapshot stats;
  stats.server_id = "0123";
  stats.stamp = Ns(99);
  stats.frames = 1;
  stats.transforms_total = 2;
  stats.transforms_per_s = 3.5;
  stats.requests_total = 4;
  stats.requests_per_s = 5.5;
  stats.reply_latency_p50_us = 6.5;
  stats.reply_latency_p99_us = 7.5;
  stats.errors = 8;
  stats.dropped_samples = 9;
  stats.pose_streams = 10;
  stats.pose_failures = 11;
  stats.parked_requests = 12;
  stats.clients = 13;
  stats.refused_requests = 14;
  stats.dropped_replies = 15;
  stats.pending_waits = 16;
  stats.reply_writers = 17;
  core::MatrixRep m;
  m.rows = {{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}};
  return {
      core::Reply(core::Error{core::ErrorCode::kExtrapolation, "Lookup would require extrapolation into the future",
                              core::ExtrapolationKind::kFuture}),
      core::Reply(core::SetReply{}),
      core::Reply(core::LookupReply{core::StampedTransform{Ns(5), X}}),
      core::Reply(core::CanTransformReply{}),
      core::Reply(core::CanTransformReply{core::Error{core::ErrorCode::kConnectivity, "two trees",
                                                      core::ExtrapolationKind::kNone}}),
      core::Reply(core::TransformPointReply{Ns(6), Eigen::Vector3d(7, 8, 9)}),
      core::Reply(core::TransformPointReply{Ns(6), core::PoseOutput{{1, 1, 1}, X.rotation()}}),
      core::Reply(frames),
      core::Reply(core::ConvertReply{core::EulerRep{"zyx", {1, 2, 3}, false}, true}),
      core::Reply(core::ConvertReply{m, false}),
      core::GraphResult{"digraph framegraph {\n}\n"},
      core::StatsResult{stats},
      core::StreamResult{},
      core::PongResult{},
      // The algebra's results.
      core::Reply(core::RotationListReply{{core::ConvertReply{m, false},
                                           core::ConvertReply{core::RpyRep{0.1, 1.5707963267948966, 0, false}, true}}}),
      core::Reply(core::VectorsReply{{Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(-1e-300, 0, 1e300)}}),
      core::Reply(core::AngleReply{3.141592653589793}),
      core::Reply(core::PoseReply{core::PoseResult{{1, -2, 3}, core::ConvertReply{core::QuaternionRep{{1, 0, 0, 0}}, false}}}),
      core::Reply(core::PoseListReply{{core::PoseResult{{0, 0, 0}, core::ConvertReply{m, false}},
                                       core::PoseResult{{5, 6, 7}, core::ConvertReply{core::EulerRep{"XYX", {1, 2, 3}, true}, true}}}}),
  };
}

// ---- mapping round trips without DDS ---------------------------------------------------------
TEST(WireMappingTest, EveryOpRoundTrips) {
  const std::vector<core::ServiceOp> ops = EveryOp();
  ASSERT_TRUE(CheckWireLimits(ops));
  const WireRequest wire(Guid128{1, 2}, 3, ops);
  ASSERT_EQ(wire.get().ops._length, ops.size());
  EXPECT_EQ(wire.get().header.client_hi, 1u);
  EXPECT_EQ(wire.get().header.seq, 3u);
  for (std::size_t i = 0; i < ops.size(); ++i) {
    core::Result<core::ServiceOp> back = FromWire(wire.get().ops._buffer[i]);
    ASSERT_TRUE(back.ok()) << Str(ops[i]) << ": " << back.error().message;
    EXPECT_EQ(Str(*back), Str(ops[i]));
    EXPECT_EQ(static_cast<std::uint32_t>(KindOf(ops[i])), wire.get().ops._buffer[i]._d);
  }
}

TEST(WireMappingTest, EveryResultRoundTrips) {
  const std::vector<core::ServiceResult> results = EveryResult();
  const WireReply wire(Guid128{4, 5}, 6, results);
  ASSERT_EQ(wire.get().results._length, results.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    EXPECT_EQ(Str(FromWire(wire.get().results._buffer[i])), Str(results[i]));
    EXPECT_EQ(static_cast<std::uint32_t>(ShapeOf(results[i])), wire.get().results._buffer[i]._d);
  }
}

TEST(WireMappingTest, TransformBatchesPoseSamplesAndStatsRoundTrip) {
  core::SetRequest s;
  s.parent = "map";
  s.child = "odom";
  s.stamp = Ns(1'500'000'000'250'000'000);
  s.p_PoCo_P = {1, 2, 3};
  s.q_PC = {0.1, 0.2, 0.3, 0.4};
  const std::vector<core::SetRequest> transforms = {s};
  const WireTransformBatch batch("me", transforms);
  EXPECT_EQ(AuthorityOf(batch.get()), "me");
  EXPECT_EQ(Str(core::ServiceOp(core::Request(FromWire(batch.get().transforms._buffer[0], false, "me")))),
            Str(core::ServiceOp(core::Request([&] {
              core::SetRequest e = s;
              e.authority = "me";
              return e;
            }()))));
  const RosTfMessage ros(transforms);
  // ROS's order is x, y, z, w on the wire; the mapping carries names, never positions.
  EXPECT_EQ(ros.get().transforms._buffer[0].transform.rotation.w, 0.1);
  EXPECT_EQ(ros.get().transforms._buffer[0].transform.rotation.x, 0.2);
  const core::SetRequest back = FromRos(ros.get().transforms._buffer[0], true, "rt/tf_static");
  EXPECT_EQ(Str(core::ServiceOp(core::Request(back))), Str(core::ServiceOp(core::Request([&] {
              core::SetRequest e = s;
              e.is_static = true;
              e.authority = "rt/tf_static";
              return e;
            }()))));

  core::PoseStreamSample pose;
  pose.stream = "base";
  pose.target = "map";
  pose.source = "base_link";
  pose.stamp = Ns(77);
  pose.X_target_source = core::RigidTransform(core::Rotation::MakeUnchecked(Eigen::Quaterniond(0, 0, 1, 0)),
                                              Eigen::Vector3d(3, 2, 1));
  pose.seq = 9;
  const core::PoseStreamSample pose_back = FromWire(ToWire(pose));
  EXPECT_EQ(pose_back.stream, "base");
  EXPECT_EQ(pose_back.seq, 9u);
  EXPECT_EQ(pose_back.stamp, pose.stamp);
  EXPECT_EQ(Str(pose_back.X_target_source.rotation()), Str(pose.X_target_source.rotation()));
  EXPECT_EQ(StreamNameOf(PoseStreamKey(pose.stream)), "base");

  const auto stats = std::get<core::StatsResult>(EveryResult()[11]).stats;
  EXPECT_EQ(Str(FromWire(ToWire(stats))), Str(stats));
}

// ---- refusals --------------------------------------------------------------------------------
// Issue 11, defect 5: 4294967297.25 s went out as 1.249999872 s and the reply said ok.
TEST(WireMappingTest, StampsBeyondInt32SecondsAreRefusedNotWrapped) {
  EXPECT_TRUE(FitsWire(Ns((std::int64_t{1} << 31) * 1'000'000'000 - 1)));
  EXPECT_FALSE(FitsWire(Ns((std::int64_t{1} << 31) * 1'000'000'000)));
  EXPECT_TRUE(FitsWire(Ns(-(std::int64_t{1} << 31) * 1'000'000'000)));
  EXPECT_FALSE(FitsWire(Ns(-(std::int64_t{1} << 31) * 1'000'000'000 - 1)));
  const std::vector<core::ServiceOp> wrap = {
      core::Request(core::LookupRequest{core::TransformQuery{"a", "b", core::FromSeconds(4294967297.25), {}}})};
  const core::Status s = CheckWireLimits(wrap);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(s.error().message.find("time"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("int32"), std::string::npos) << s.error().message;
  core::SetRequest set;
  set.parent = "a";
  set.child = "b";
  set.stamp = core::FromSeconds(3e9);
  const core::Status t = CheckWireLimits(std::vector<core::ServiceOp>{core::Request(set)});
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.error().message.rfind("stamp", 0), 0u) << t.error().message;
}

// Issue 11, defect 5: a name with a NUL byte was cut at the NUL on the way to the server.
TEST(WireMappingTest, StringsWithANulAreRefusedNotCut) {
  const std::string nul("base\0link", 9);
  const std::vector<std::vector<core::ServiceOp>> cases = {
      {core::Request(core::LookupRequest{core::TransformQuery{nul, "b", core::kTimeZero, {}}})},
      {core::Request(core::LookupRequest{core::TransformQuery{"a", nul, core::kTimeZero, {}}})},
      {core::CreateStreamOp{nul, "a", "b", 1}},
      {core::DeleteStreamOp{nul}},
  };
  for (const auto& ops : cases) {
    const core::Status s = CheckWireLimits(ops);
    ASSERT_FALSE(s.ok()) << Str(ops[0]);
    EXPECT_NE(s.error().message.find("NUL byte (at byte 4)"), std::string::npos) << s.error().message;
  }
  EXPECT_FALSE(CheckWireLimits(std::vector<core::ServiceOp>{
      core::WaitOp{core::TransformQuery{"a", "b", core::kTimeZero, {}}, std::chrono::hours(24 * 60)}}));
}

TEST(WireMappingTest, UnknownDiscriminatorsAreRefusedByName) {
  framegraph_wire_Op op{};
  op._d = 99;
  core::Result<core::ServiceOp> unknown = FromWire(op);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().message, "unknown op kind 99");
  op._d = static_cast<std::uint32_t>(OpKind::kConvert);
  op._u.convert.from._d = 6;
  core::Result<core::ServiceOp> rep = FromWire(op);
  ASSERT_FALSE(rep.ok());
  EXPECT_EQ(rep.error().message, "convert: 'from': unknown representation kind 6");
  op._u.convert.from._d = 0;
  op._u.convert.to_kind = 6;
  EXPECT_EQ(FromWire(op).error().message, "convert: unknown 'to' kind 6");

  framegraph_wire_ResultBody body{};
  body._d = 99;  // (12-16 are the algebra's results)
  const core::ServiceResult shape = FromWire(body);
  ASSERT_TRUE(core::IsError(shape));
  EXPECT_EQ(std::get<core::Error>(core::AsReply(shape)),
            (core::Error{core::ErrorCode::kParse, "unknown result shape 99", core::ExtrapolationKind::kNone}));
  body._d = 0;
  body._u.error.code = 42;
  body._u.error.message = const_cast<char*>("from a newer server");
  const core::ServiceResult code = FromWire(body);
  ASSERT_TRUE(core::IsError(code));
  EXPECT_EQ(std::get<core::Error>(core::AsReply(code)).message, "unknown error code 42: from a newer server");
}

// ---- through real CDR ------------------------------------------------------------------------
/// Writes `sample` on a fresh loopback topic and returns what a reader took (its loan copied out by
/// `convert`). Serialisation and deserialisation are Cyclone's own.
template <typename Wire, typename Out, typename Convert>
Out ThroughDds(const dds_topic_descriptor_t* desc, const char* topic_name, const Wire& sample, Convert convert) {
  Participant participant(static_cast<dds_domainid_t>(testing::TestDomain()));
  Entity topic = CreateTopic(participant.get(), desc, topic_name);
  Qos qos = std::move(Qos().Reliable().KeepAll());
  Entity reader(dds_create_reader(participant.get(), topic.get(), qos.get(), nullptr), "dds_create_reader");
  Entity writer(dds_create_writer(participant.get(), topic.get(), qos.get(), nullptr), "dds_create_writer");
  CheckDds(dds_write(writer.get(), &sample), "dds_write");
  Out out{};
  bool got = false;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!got && std::chrono::steady_clock::now() < deadline) {
    TakeEach<Wire>(reader.get(), [&](const Wire& w) {
      out = convert(w);
      got = true;
    });
    if (!got) std::this_thread::sleep_for(1ms);
  }
  EXPECT_TRUE(got) << "no sample on " << topic_name;
  return out;
}

TEST(WireMappingTest, RequestsAndRepliesRoundTripThroughCdr) {
  const std::vector<core::ServiceOp> ops = EveryOp();
  const WireRequest request(Guid128{7, 8}, 9, ops);
  const auto back = ThroughDds<framegraph_wire_Request, std::vector<std::string>>(
      &framegraph_wire_Request_desc, "test/request", request.get(), [](const framegraph_wire_Request& r) {
        std::vector<std::string> out;
        for (std::uint32_t i = 0; i < r.ops._length; ++i) {
          core::Result<core::ServiceOp> op = FromWire(r.ops._buffer[i]);
          out.push_back(op ? Str(*op) : op.error().message);
        }
        return out;
      });
  ASSERT_EQ(back.size(), ops.size());
  for (std::size_t i = 0; i < ops.size(); ++i) EXPECT_EQ(back[i], Str(ops[i]));

  const std::vector<core::ServiceResult> results = EveryResult();
  const WireReply reply(Guid128{7, 8}, 9, results);
  const auto replies = ThroughDds<framegraph_wire_Reply, std::vector<std::string>>(
      &framegraph_wire_Reply_desc, "test/reply", reply.get(), [](const framegraph_wire_Reply& r) {
        std::vector<std::string> out;
        for (std::uint32_t i = 0; i < r.results._length; ++i) out.push_back(Str(FromWire(r.results._buffer[i])));
        return out;
      });
  ASSERT_EQ(replies.size(), results.size());
  for (std::size_t i = 0; i < results.size(); ++i) EXPECT_EQ(replies[i], Str(results[i]));
}

TEST(WireMappingTest, TransformBatchesAndTfMessagesRoundTripThroughCdr) {
  core::SetRequest s;
  s.parent = "map";
  s.child = "odom";
  s.stamp = Ns(1'500'000'000'250'000'000);
  s.p_PoCo_P = {1, 2, 3};
  s.q_PC = {0.1, 0.2, 0.3, 0.4};
  const std::vector<core::SetRequest> transforms = {s, s};
  const WireTransformBatch batch("me", transforms);
  const std::string expected = Str(core::ServiceOp(core::Request([&] {
    core::SetRequest e = s;
    e.authority = "me";
    return e;
  }())));
  const auto got = ThroughDds<framegraph_wire_TransformBatch, std::vector<std::string>>(
      &framegraph_wire_TransformBatch_desc, "test/tf", batch.get(), [](const framegraph_wire_TransformBatch& b) {
        std::vector<std::string> out;
        for (std::uint32_t i = 0; i < b.transforms._length; ++i) {
          out.push_back(Str(core::ServiceOp(core::Request(FromWire(b.transforms._buffer[i], false, AuthorityOf(b))))));
        }
        return out;
      });
  EXPECT_EQ(got, (std::vector<std::string>{expected, expected}));

  const RosTfMessage ros(transforms);
  const auto ros_got = ThroughDds<tf2_msgs_msg_dds__TFMessage_, std::vector<std::string>>(
      &tf2_msgs_msg_dds__TFMessage__desc, "test/rt_tf", ros.get(), [](const tf2_msgs_msg_dds__TFMessage_& m) {
        std::vector<std::string> out;
        for (std::uint32_t i = 0; i < m.transforms._length; ++i) {
          out.push_back(Str(core::ServiceOp(core::Request(FromRos(m.transforms._buffer[i], false, "me")))));
        }
        return out;
      });
  EXPECT_EQ(ros_got, (std::vector<std::string>{expected, expected}));
}

}  // namespace
}  // namespace framegraph::transport
