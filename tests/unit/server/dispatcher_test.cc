// The dispatcher without DDS: every op kind answered as its own (never as another), waits capped
// and gone with their client, the future-stamp rule, and batches.
#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/service.h"
#include "framegraph/server/dispatcher.h"

namespace framegraph::server {
namespace {

using namespace std::chrono_literals;
using Clock = Timers::Clock;

/// Timers that run only when the test says so.
class ManualTimers final : public Timers {
 public:
  void At(Clock::time_point at, std::function<void()> fn) override { pending_.emplace(at, std::move(fn)); }
  /// Runs everything due at or before `now`.
  void RunUntil(Clock::time_point now) {
    while (!pending_.empty() && pending_.begin()->first <= now) {
      auto fn = std::move(pending_.begin()->second);
      pending_.erase(pending_.begin());
      fn();
    }
  }
  std::size_t size() const { return pending_.size(); }

 private:
  std::multimap<Clock::time_point, std::function<void()>> pending_;
};

class RecordingResponder final : public Responder {
 public:
  void Respond(const RequestContext& request, std::vector<core::ServiceResult> results) override {
    std::lock_guard lock(mutex_);
    answers_.push_back({request, std::move(results)});
  }
  struct Answer {
    RequestContext request;
    std::vector<core::ServiceResult> results;
  };
  std::vector<Answer> answers() {
    std::lock_guard lock(mutex_);
    return answers_;
  }

 private:
  std::mutex mutex_;
  std::vector<Answer> answers_;
};

class FakeStreams final : public PoseStreamRegistry {
 public:
  core::Status Create(const core::CreateStreamOp& op) override {
    if (op.name == "taken") return core::InvalidArgument("pose stream 'taken' already exists");
    created.push_back(op.name);
    return core::Ok{};
  }
  core::Status Delete(const core::DeleteStreamOp& op) override {
    deleted.push_back(op.name);
    return core::Ok{};
  }
  void GraphChanged() override { ++changes; }
  std::vector<std::string> created;
  std::vector<std::string> deleted;
  int changes = 0;
};

class FakeStats final : public StatsSource {
 public:
  core::StatsSnapshot Snapshot() override {
    core::StatsSnapshot s;
    s.server_id = "fake";
    s.frames = 42;
    return s;
  }
};

core::TimePoint Sec(double s) { return core::FromSeconds(s); }

/// The error a result holds, or a kParse placeholder that no assertion expects.
core::Error ErrorIn(const core::ServiceResult& r) {
  const core::Error* e = core::ErrorOf(r);
  return e != nullptr ? *e : core::Error{core::ErrorCode::kParse, "<not an error>", core::ExtrapolationKind::kNone};
}
core::Error ErrorIn(const std::optional<core::ServiceResult>& r) {
  return r ? ErrorIn(*r) : core::Error{core::ErrorCode::kParse, "<no result>", core::ExtrapolationKind::kNone};
}

core::SetRequest Set(std::string parent, std::string child, double stamp_s, bool is_static = false) {
  core::SetRequest s;
  s.parent = std::move(parent);
  s.child = std::move(child);
  s.stamp = Sec(stamp_s);
  s.is_static = is_static;
  return s;
}

core::ServiceOp Lookup(std::string target, std::string source, double t = 0) {
  return core::Request(core::LookupRequest{core::TransformQuery{std::move(target), std::move(source), Sec(t), {}}});
}

struct DispatcherTest : ::testing::Test {
  DispatcherTest() : dispatcher(graph, streams, stats, timers, responder, Limits(), [this] { return wall_now; }) {}
  static DispatchLimits Limits() {
    DispatchLimits l;
    l.max_pending_waits = 4;
    l.max_pending_waits_per_client = 2;
    l.max_wait_timeout = 10s;
    l.future_stamp_tolerance = 60s;
    return l;
  }
  RequestContext Ctx(std::uint64_t client, std::uint64_t seq) { return RequestContext{{client, client}, seq, t0}; }
  core::ServiceOp Wait(std::string target, std::string source, core::Duration timeout) {
    return core::WaitOp{core::TransformQuery{std::move(target), std::move(source), core::kTimeZero, {}}, timeout};
  }

  core::FrameGraph graph;
  ManualTimers timers;
  RecordingResponder responder;
  FakeStreams streams;
  FakeStats stats;
  core::TimePoint wall_now = Sec(1000);
  Clock::time_point t0 = Clock::now();
  Dispatcher dispatcher;
};

// Every op kind gets its own result type: the dispatcher's visit has one overload per kind, and
// core::Answers agrees with what came back.
TEST_F(DispatcherTest, EveryOpKindIsAnsweredAsItself) {
  const std::vector<core::ServiceOp> ops = {
      core::Request(Set("world", "base", 10)),
      Lookup("world", "base"),
      core::Request(core::CanTransformRequest{core::TransformQuery{"world", "base", core::kTimeZero, {}}}),
      core::Request(core::TransformPointRequest{core::TransformQuery{"world", "base", core::kTimeZero, {}},
                                                Eigen::Vector3d(1, 2, 3)}),
      core::Request(core::TransformPointRequest{core::TransformQuery{"world", "base", core::kTimeZero, {}},
                                                core::PoseInput{}}),
      core::Request(core::FramesRequest{}),
      core::Request(core::ConvertRequest{core::RpyRep{0, 0, 90, true}, core::RotationKind::kQuaternion, "", false}),
      core::GraphOp{},
      core::CreateStreamOp{"s", "world", "base", 10},
      core::DeleteStreamOp{"s"},
      core::StatsOp{},
      core::PingOp{},
  };
  for (std::size_t i = 0; i < ops.size(); ++i) {
    std::optional<core::ServiceResult> r = dispatcher.Dispatch(ops[i], Ctx(1, i));
    ASSERT_TRUE(r.has_value()) << core::OpName(ops[i]);
    EXPECT_FALSE(core::IsError(*r)) << core::OpName(ops[i]) << ": " << ErrorIn(r).message;
    EXPECT_TRUE(core::Answers(ops[i], *r)) << core::OpName(ops[i]) << " answered as something else";
  }
  // And no op answers another's: a stats result is not a pong, a pong not a stream result.
  EXPECT_FALSE(core::Answers(core::PingOp{}, core::StatsResult{}));
  EXPECT_FALSE(core::Answers(core::StatsOp{}, core::PongResult{}));
  EXPECT_FALSE(core::Answers(Lookup("a", "b"), core::ServiceResult(core::Reply(core::SetReply{}))));
  EXPECT_EQ(streams.created, std::vector<std::string>{"s"});
  EXPECT_EQ(streams.deleted, std::vector<std::string>{"s"});
  EXPECT_EQ(std::get<core::StatsResult>(*dispatcher.Dispatch(core::StatsOp{}, Ctx(1, 99))).stats.frames, 42u);
}

TEST_F(DispatcherTest, ASetTellsThePoseStreamsOnlyWhenItWentIn) {
  ASSERT_FALSE(core::IsError(*dispatcher.Dispatch(core::Request(Set("world", "base", 10)), Ctx(1, 1))));
  EXPECT_EQ(streams.changes, 1);
  ASSERT_TRUE(core::IsError(*dispatcher.Dispatch(core::Request(Set("world", "world", 10)), Ctx(1, 2))));
  EXPECT_EQ(streams.changes, 1);
}

TEST_F(DispatcherTest, StreamErrorsAreErrorResults) {
  std::optional<core::ServiceResult> r = dispatcher.Dispatch(core::CreateStreamOp{"taken", "a", "b", 1}, Ctx(1, 1));
  ASSERT_TRUE(r && core::IsError(*r));
  EXPECT_NE(ErrorIn(r).message.find("already exists"), std::string::npos);
}

// Issue 11, defect 7: a frame once stamped far in the future poisoned it for all current data.
TEST_F(DispatcherTest, ASetStampedTooFarAheadIsRefused) {
  std::optional<core::ServiceResult> r =
      dispatcher.Dispatch(core::Request(Set("world", "base", 1000 + 61)), Ctx(1, 1));
  ASSERT_TRUE(r && core::IsError(*r));
  EXPECT_EQ(ErrorIn(r).code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(ErrorIn(r).message.find("ahead of the server's clock"), std::string::npos)
      << ErrorIn(r).message;
  // Within the tolerance, and statics (their stamp means nothing), go in.
  EXPECT_FALSE(core::IsError(*dispatcher.Dispatch(core::Request(Set("world", "base", 1000 + 59)), Ctx(1, 2))));
  EXPECT_FALSE(core::IsError(*dispatcher.Dispatch(core::Request(Set("world", "mount", 1e6, true)), Ctx(1, 3))));
}

TEST_F(DispatcherTest, AWaitIsAnsweredWhenTheTransformArrives) {
  EXPECT_FALSE(dispatcher.Dispatch(Wait("world", "base", 5s), Ctx(1, 7)).has_value());
  EXPECT_EQ(dispatcher.pending_waits(), 1u);
  EXPECT_TRUE(responder.answers().empty());
  ASSERT_FALSE(core::IsError(*dispatcher.Dispatch(core::Request(Set("world", "base", 10)), Ctx(2, 1))));
  const auto answers = responder.answers();
  ASSERT_EQ(answers.size(), 1u);
  EXPECT_EQ(answers[0].request.seq, 7u);
  ASSERT_EQ(answers[0].results.size(), 1u);
  EXPECT_TRUE(core::Answers(Wait("world", "base", 5s), answers[0].results[0]));
  EXPECT_FALSE(core::IsError(answers[0].results[0]));
  EXPECT_EQ(dispatcher.pending_waits(), 0u);
}

TEST_F(DispatcherTest, AWaitTimesOutOnceWithTheReason) {
  EXPECT_FALSE(dispatcher.Dispatch(Wait("world", "nowhere", 2s), Ctx(1, 7)).has_value());
  timers.RunUntil(t0 + 1s);
  EXPECT_TRUE(responder.answers().empty());
  timers.RunUntil(t0 + 2s);
  const auto answers = responder.answers();
  ASSERT_EQ(answers.size(), 1u);
  const core::Error e = ErrorIn(answers[0].results[0]);
  EXPECT_EQ(e.code, core::ErrorCode::kTimeout);
  EXPECT_NE(e.message.find("Timed out after 2.000 s"), std::string::npos) << e.message;
  // Only once, even if the transform arrives afterwards.
  ASSERT_FALSE(core::IsError(*dispatcher.Dispatch(core::Request(Set("world", "nowhere", 10)), Ctx(2, 1))));
  EXPECT_EQ(responder.answers().size(), 1u);
}

// Issue 11, defect 6: 100,000 waits with huge timeouts added 73 MB and outlived their client.
TEST_F(DispatcherTest, WaitsAreCappedPerClientAndInTotalAndTheirTimeoutIsBounded) {
  std::optional<core::ServiceResult> too_long = dispatcher.Dispatch(Wait("a", "b", 11s), Ctx(1, 1));
  ASSERT_TRUE(too_long && core::IsError(*too_long));
  EXPECT_NE(ErrorIn(too_long).message.find("maxWaitTimeoutS"), std::string::npos);

  EXPECT_FALSE(dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(1, 2)).has_value());
  EXPECT_FALSE(dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(1, 3)).has_value());
  std::optional<core::ServiceResult> third = dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(1, 4));
  ASSERT_TRUE(third && core::IsError(*third));
  EXPECT_NE(ErrorIn(third).message.find("maxPendingWaitsPerClient"), std::string::npos);

  EXPECT_FALSE(dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(2, 1)).has_value());
  EXPECT_FALSE(dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(3, 1)).has_value());
  std::optional<core::ServiceResult> over = dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(4, 1));
  ASSERT_TRUE(over && core::IsError(*over));
  EXPECT_NE(ErrorIn(over).message.find("maxPendingWaits"), std::string::npos);
  EXPECT_EQ(dispatcher.pending_waits(), 4u);
}

TEST_F(DispatcherTest, AClientsWaitsGoWithItUnanswered) {
  EXPECT_FALSE(dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(1, 1)).has_value());
  EXPECT_FALSE(dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(2, 1)).has_value());
  dispatcher.ForgetClient(ClientId{1, 1});
  EXPECT_EQ(dispatcher.pending_waits(), 1u);
  timers.RunUntil(t0 + 10s);
  const auto answers = responder.answers();
  ASSERT_EQ(answers.size(), 1u);  // only client 2's timeout
  EXPECT_EQ(answers[0].request.client, (ClientId{2, 2}));
  // The slot it held is free again.
  EXPECT_FALSE(dispatcher.Dispatch(Wait("a", "b", 5s), Ctx(1, 2)).has_value());
}

TEST_F(DispatcherTest, OnlyCoreRequestsShareABatch) {
  const core::ServiceResult ok = dispatcher.DispatchInBatch(core::ServiceOp(core::Request(core::FramesRequest{})), Ctx(1, 1));
  EXPECT_FALSE(core::IsError(ok));
  const core::ServiceResult ping = dispatcher.DispatchInBatch(core::ServiceOp(core::PingOp{}), Ctx(1, 2));
  ASSERT_TRUE(core::IsError(ping));
  EXPECT_NE(ErrorIn(ping).message.find("ping cannot be part of a batch"), std::string::npos);
  const core::ServiceResult bad = dispatcher.DispatchInBatch(core::Result<core::ServiceOp>(core::InvalidArgument("x")), Ctx(1, 3));
  ASSERT_TRUE(core::IsError(bad));
  EXPECT_EQ(ErrorIn(bad).message, "x");
}

class RecordingAcceptedChanges final : public AcceptedChanges {
 public:
  core::Status SetAccepted(const core::SetRequest& set) override {
    sets.push_back(set.child);
    return core::Ok{};
  }
  core::Status StreamCreated(const core::CreateStreamOp& op) override {
    created.push_back(op.name);
    return core::Ok{};
  }
  core::Status StreamDeleted(const core::DeleteStreamOp& op) override {
    deleted.push_back(op.name);
    return core::Ok{};
  }
  std::vector<std::string> sets, created, deleted;
};

// Authorization (RequestContext::may_mutate, decided by the server): set, create_stream and
// delete_stream from a caller that may not mutate are refused with an error naming the subject
// and the config field, and reach neither the graph, the streams nor the durable state; reads
// from the same caller are answered; a caller that may mutate is served as before.
struct DispatcherAuthorizationTest : DispatcherTest {
  DispatcherAuthorizationTest()
      : durable_dispatcher(graph, streams, stats, timers, responder, Limits(), [this] { return wall_now; }, &accepted) {}
  RequestContext Caller(bool may_mutate, const std::string* subject) {
    RequestContext ctx = Ctx(7, 1);
    ctx.may_mutate = may_mutate;
    ctx.subject = subject;
    return ctx;
  }
  RecordingAcceptedChanges accepted;
  Dispatcher durable_dispatcher;
  const std::string client_subject = "CN=client,O=framegraph";
};

TEST_F(DispatcherAuthorizationTest, MutatingOpsOfACallerThatMayNotAreRefused) {
  const RequestContext client = Caller(false, &client_subject);
  const std::vector<std::pair<std::string, core::ServiceOp>> mutating = {
      {"set", core::Request(Set("world", "vandal", 999))},
      {"create_stream", core::CreateStreamOp{"s1", "world", "vandal", 10}},
      {"delete_stream", core::DeleteStreamOp{"s0"}},
  };
  for (const auto& [name, op] : mutating) {
    const auto r = durable_dispatcher.Dispatch(op, client);
    ASSERT_TRUE(r.has_value()) << name;
    const core::Error e = ErrorIn(r);
    EXPECT_EQ(e.code, core::ErrorCode::kInvalidArgument) << name;
    EXPECT_NE(e.message.find(name + " refused"), std::string::npos) << e.message;
    EXPECT_NE(e.message.find("subject CN=client,O=framegraph"), std::string::npos) << e.message;
    EXPECT_NE(e.message.find("authorization.mutatingSubjects"), std::string::npos) << e.message;
  }
  // Nothing reached the graph, the streams or the durable state.
  EXPECT_TRUE(graph.Frames().empty());
  EXPECT_TRUE(streams.created.empty());
  EXPECT_TRUE(streams.deleted.empty());
  EXPECT_EQ(streams.changes, 0);
  EXPECT_TRUE(accepted.sets.empty());
  EXPECT_TRUE(accepted.created.empty());
  EXPECT_TRUE(accepted.deleted.empty());

  // A set inside a batch is refused the same way; the batch's other ops are answered.
  const core::ServiceResult in_batch =
      durable_dispatcher.DispatchInBatch(core::ServiceOp(core::Request(Set("world", "vandal", 999))), client);
  EXPECT_NE(ErrorIn(in_batch).message.find("set refused: subject CN=client,O=framegraph"), std::string::npos)
      << ErrorIn(in_batch).message;
  EXPECT_TRUE(graph.Frames().empty());
  EXPECT_FALSE(core::IsError(
      durable_dispatcher.DispatchInBatch(core::ServiceOp(core::Request(core::FramesRequest{})), client)));
}

TEST_F(DispatcherAuthorizationTest, AnUnrecognisedCallerIsRefusedWithoutAName) {
  const auto r = durable_dispatcher.Dispatch(core::Request(Set("world", "a", 999)), Caller(false, nullptr));
  const core::Error e = ErrorIn(r);
  EXPECT_EQ(e.code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(e.message.find("set refused: the requesting participant's authenticated subject may not"),
            std::string::npos)
      << e.message;
  EXPECT_TRUE(graph.Frames().empty());
}

TEST_F(DispatcherAuthorizationTest, ReadsAreAnsweredAndAnAllowedCallerMutates) {
  const std::string admin = "CN=admin,O=framegraph";
  const RequestContext allowed = Caller(true, &admin);
  EXPECT_FALSE(core::IsError(*durable_dispatcher.Dispatch(core::Request(Set("world", "a", 999)), allowed)));
  EXPECT_FALSE(core::IsError(*durable_dispatcher.Dispatch(core::CreateStreamOp{"s1", "world", "a", 10}, allowed)));
  EXPECT_FALSE(core::IsError(*durable_dispatcher.Dispatch(core::DeleteStreamOp{"s1"}, allowed)));
  EXPECT_EQ(accepted.sets, std::vector<std::string>{"a"});
  EXPECT_EQ(streams.created, std::vector<std::string>{"s1"});
  EXPECT_EQ(streams.deleted, std::vector<std::string>{"s1"});
  // The refused caller still reads what the allowed one wrote.
  const auto lookup = durable_dispatcher.Dispatch(Lookup("world", "a"), Caller(false, &client_subject));
  ASSERT_TRUE(lookup.has_value());
  EXPECT_FALSE(core::IsError(*lookup)) << ErrorIn(lookup).message;
  EXPECT_FALSE(core::IsError(*durable_dispatcher.Dispatch(core::PingOp{}, Caller(false, &client_subject))));
}

TEST(GraphvizTextTest, NamesAreQuotedAndStaticsLabelled) {
  std::vector<core::FrameInfo> frames(2);
  frames[0].name = "map";
  frames[1].name = "a \"quoted\" frame";
  frames[1].parent = "map";
  frames[1].is_static = true;
  const std::string dot = Dispatcher::GraphvizText(frames);
  EXPECT_NE(dot.find("\"map\";"), std::string::npos) << dot;
  EXPECT_NE(dot.find("\"map\" -> \"a \\\"quoted\\\" frame\" [label=\"static\"]"), std::string::npos) << dot;
}

}  // namespace
}  // namespace framegraph::server
