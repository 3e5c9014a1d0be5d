// Unit tests of framegraph-load's pieces, no DDS: the reply checker, the server-counter
// arithmetic, the worker handshake (encoding and the parent's side against a scripted worker),
// the options and the report's keys.
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <gtest/gtest.h>

#include "checker.h"
#include "options.h"
#include "report.h"
#include "trajectory.h"
#include "worker.h"

namespace framegraph::load {
namespace {

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;
constexpr std::int64_t kPeriod = 10'000'000;  // 100 Hz

core::Reply LookupReplyOf(const Trajectory& traj, int target, int source, std::int64_t t_ns) {
  core::LookupReply l;
  l.transform.stamp = core::FromNanoseconds(t_ns);
  l.transform.X_target_source = traj.Expected(target, source, t_ns);
  return l;
}

core::Reply ErrorReply(core::ErrorCode code) {
  core::Error e;
  e.code = code;
  e.message = "because";
  return e;
}

core::ServiceResult ResultOf(core::Reply reply) { return core::ServiceResult(std::move(reply)); }

/// A lookup of target <- source at t_ns.
Expectation LookupAt(int target, int source, std::int64_t t_ns) {
  Expectation e;
  e.kind = Expectation::kAt;
  e.target = target;
  e.source = source;
  e.t_ns = t_ns;
  return e;
}

// ---- Check ------------------------------------------------------------------------------------
TEST(LoadCheckTest, ExactInterpolatedLookupIsOk) {
  const Trajectory traj(8, 4, kT0);
  const Expectation e = LookupAt(1, 6, kT0 + 123'456'789);
  std::string why;
  EXPECT_EQ(Check(traj, kPeriod, e, LookupReplyOf(traj, 1, 6, e.t_ns), &why), Verdict::kOk) << why;
}

TEST(LoadCheckTest, WrongPoseStampOrTypeIsWrong) {
  const Trajectory traj(8, 4, kT0);
  Expectation e = LookupAt(-1, 3, kT0 + 500'000'000);
  std::string why;
  // Another pair's pose.
  EXPECT_EQ(Check(traj, kPeriod, e, LookupReplyOf(traj, -1, 2, e.t_ns), &why), Verdict::kWrong);
  EXPECT_NE(why.find("off by"), std::string::npos) << why;
  // The right pose, off by 2e-6 m (just past the tolerance).
  core::Reply nudged = LookupReplyOf(traj, -1, 3, e.t_ns);
  auto& X = std::get<core::LookupReply>(nudged).transform.X_target_source;
  X = core::RigidTransform(X.rotation(), X.translation() + Eigen::Vector3d(2 * kTolerance, 0, 0));
  EXPECT_EQ(Check(traj, kPeriod, e, nudged, &why), Verdict::kWrong);
  // The right pose at another stamp.
  EXPECT_EQ(Check(traj, kPeriod, e, LookupReplyOf(traj, -1, 3, e.t_ns + 1), &why), Verdict::kWrong);
  EXPECT_NE(why.find("stamp"), std::string::npos) << why;
  // Another reply type.
  EXPECT_EQ(Check(traj, kPeriod, e, core::Reply(core::ConvertReply{}), &why), Verdict::kWrong);
  EXPECT_NE(why.find("unexpected reply type"), std::string::npos) << why;
}

TEST(LoadCheckTest, LatestMustBeAPublishedStamp) {
  const Trajectory traj(8, 4, kT0);
  Expectation e;
  e.kind = Expectation::kLatest;
  e.target = 0;
  e.source = 2;
  std::string why;
  EXPECT_EQ(Check(traj, kPeriod, e, LookupReplyOf(traj, 0, 2, kT0 + 7 * kPeriod), &why), Verdict::kOk) << why;
  EXPECT_EQ(Check(traj, kPeriod, e, LookupReplyOf(traj, 0, 2, kT0 + 7 * kPeriod + 1), &why), Verdict::kWrong);
  EXPECT_NE(why.find("not a published stamp"), std::string::npos) << why;
  EXPECT_EQ(Check(traj, kPeriod, e, LookupReplyOf(traj, 0, 2, kT0 - kPeriod), &why), Verdict::kWrong);
}

TEST(LoadCheckTest, ErrorsAreErrorsAndTimeoutsTimeouts) {
  const Trajectory traj(8, 4, kT0);
  const Expectation e;
  std::string why;
  EXPECT_EQ(Check(traj, kPeriod, e, ErrorReply(core::ErrorCode::kTimeout), &why), Verdict::kTimeout);
  EXPECT_EQ(Check(traj, kPeriod, e, ErrorReply(core::ErrorCode::kLookup), &why), Verdict::kError);
  EXPECT_NE(why.find("because"), std::string::npos) << why;
}

core::Reply FutureReply(std::string_view latest) {
  core::Error e;
  e.code = core::ErrorCode::kExtrapolation;
  e.extrapolation = core::ExtrapolationKind::kFuture;
  e.message = "Lookup would require extrapolation into the future.  Requested time 1700000000.123457 but the latest "
              "data is at time " + std::string(latest) + ", when looking up transform from frame [f6] to frame [f1]";
  return e;
}

TEST(LoadCheckTest, FutureExtrapolationIsBehindOnlyBeforeTheAskedTimeAndOnTheGrid) {
  const Trajectory traj(8, 4, kT0);
  Expectation e = LookupAt(1, 6, kT0 + 123'456'789);
  std::string why;
  // kT0 = 1'700'000'000 s: 0.12 s is the publisher's 12th period, before the asked 0.123456789 s.
  EXPECT_EQ(Check(traj, kPeriod, e, FutureReply("1700000000.120000"), &why), Verdict::kBehind) << why;
  // Not a published stamp, after the asked time, unparsable: the server is wrong, not behind.
  EXPECT_EQ(Check(traj, kPeriod, e, FutureReply("1700000000.125000"), &why), Verdict::kError);
  EXPECT_EQ(Check(traj, kPeriod, e, FutureReply("1700000000.130000"), &why), Verdict::kError);
  EXPECT_EQ(Check(traj, kPeriod, e, FutureReply("1700000000.12"), &why), Verdict::kError);
  EXPECT_EQ(Check(traj, kPeriod, e, FutureReply("x"), &why), Verdict::kError);
  // A latest lookup is never asked past the data: a future extrapolation there is an error.
  e.kind = Expectation::kLatest;
  EXPECT_EQ(Check(traj, kPeriod, e, FutureReply("1700000000.120000"), &why), Verdict::kError);
}

TEST(LoadCheckTest, ConvertIsCheckedAgainstEigen) {
  const Trajectory traj(1, 1, kT0);
  Expectation e;
  e.kind = Expectation::kConvert;
  e.q_expected = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  core::ConvertReply c;
  c.result = core::QuaternionRep{{e.q_expected.w(), e.q_expected.x(), e.q_expected.y(), e.q_expected.z()}};
  std::string why;
  EXPECT_EQ(Check(traj, kPeriod, e, core::Reply(c), &why), Verdict::kOk) << why;
  c.result = core::QuaternionRep{{1, 0, 0, 0}};
  EXPECT_EQ(Check(traj, kPeriod, e, core::Reply(c), &why), Verdict::kWrong);
}

// ---- Record -----------------------------------------------------------------------------------
TEST(LoadRecordTest, CountsARequestOnceByItsWorstVerdict) {
  const Trajectory traj(8, 4, kT0);
  std::vector<Expectation> ex(2);
  ex[0].kind = ex[1].kind = Expectation::kAt;
  ex[0].source = 1;
  ex[1].source = 2;
  ex[0].t_ns = ex[1].t_ns = kT0 + 3 * kPeriod;
  const auto ok0 = ResultOf(LookupReplyOf(traj, -1, 1, ex[0].t_ns));
  const auto ok1 = ResultOf(LookupReplyOf(traj, -1, 2, ex[1].t_ns));
  const auto err = ResultOf(ErrorReply(core::ErrorCode::kLookup));
  const auto timeout = ResultOf(ErrorReply(core::ErrorCode::kTimeout));
  ClientResult out;
  Record(traj, kPeriod, ex, {ok0, ok1}, 1000, 3000, &out);
  Record(traj, kPeriod, ex, {ok0, err}, 1000, 2000, &out);
  Record(traj, kPeriod, ex, {timeout}, 1000, 9000, &out);   // the client's whole-request timeout
  Record(traj, kPeriod, ex, {ok0}, 5000, 4000, &out);       // one result for two ops; clock went back
  EXPECT_EQ(out.counts.requests, 4u);
  EXPECT_EQ(out.counts.ops, 8u);
  EXPECT_EQ(out.counts.ok, 1u);
  EXPECT_EQ(out.counts.errors, 1u);
  EXPECT_EQ(out.counts.timeouts, 1u);
  EXPECT_EQ(out.counts.wrong, 1u);
  EXPECT_EQ(out.latency_ns, (std::vector<std::uint32_t>{2000, 1000, 8000, 0}));
  EXPECT_EQ(out.counts.first_send_ns, 1000);
  EXPECT_EQ(out.counts.last_reply_ns, 9000);
  ASSERT_EQ(out.samples_of_failures.size(), 3u);
  EXPECT_NE(out.samples_of_failures[2].find("1 results for 2 ops"), std::string::npos) << out.samples_of_failures[2];
}

// ---- RequestMaker -----------------------------------------------------------------------------
TEST(LoadRequestMakerTest, StreamsAreSeededAndStayInsideThePublishedWindow) {
  const Trajectory traj(40, 4, kT0);
  const std::int64_t now = kT0 + 10'000'000'000;
  RequestMaker a(Mix::kMixed, 16, kPeriod, traj, 7), b(Mix::kMixed, 16, kPeriod, traj, 7);
  std::vector<core::ServiceOp> ops_a, ops_b;
  std::vector<Expectation> ex_a, ex_b;
  int batches = 0;
  for (int i = 0; i < 500; ++i) {
    a.Make(now, &ops_a, &ex_a);
    b.Make(now, &ops_b, &ex_b);
    ASSERT_EQ(ops_a.size(), ex_a.size());
    ASSERT_TRUE(ex_a.size() == 1 || ex_a.size() == 16) << ex_a.size();
    if (ex_a.size() == 16) ++batches;
    ASSERT_EQ(ex_a.size(), ex_b.size());
    for (std::size_t k = 0; k < ex_a.size(); ++k) {
      EXPECT_EQ(ex_a[k].kind, ex_b[k].kind);
      EXPECT_EQ(ex_a[k].source, ex_b[k].source);
      EXPECT_EQ(ex_a[k].t_ns, ex_b[k].t_ns);
      EXPECT_NE(ex_a[k].target, ex_a[k].source);
      if (ex_a[k].kind == Expectation::kAt || ex_a[k].kind == Expectation::kPoint) {
        EXPECT_GE(ex_a[k].t_ns, now - 2'000'000'000);
        EXPECT_LE(ex_a[k].t_ns, now - 500'000'000);
      }
    }
  }
  EXPECT_GT(batches, 20);  // ~10 % of 500
  // Just after t0 the window is clipped to the first published period.
  RequestMaker early(Mix::kLookupInterp, 1, kPeriod, traj, 1);
  early.Make(kT0 + 100'000'000, &ops_a, &ex_a);
  ASSERT_EQ(ex_a.size(), 1u);
  EXPECT_GE(ex_a[0].t_ns, kT0 + kPeriod);
}

TEST(LoadRequestMakerTest, BatchMixMakesBatchSizeOps) {
  const Trajectory traj(10, 2, kT0);
  RequestMaker m(Mix::kBatch, 4096, kPeriod, traj, 3);
  std::vector<core::ServiceOp> ops;
  std::vector<Expectation> ex;
  m.Make(kT0 + 5'000'000'000, &ops, &ex);
  EXPECT_EQ(ops.size(), 4096u);
  EXPECT_EQ(ex.size(), 4096u);
}

// ---- the server's counters (the "received 18446744073709429123" regression) -----------------
TEST(LoadAccountingTest, CounterDeltaRefusesACounterThatWentBackwards) {
  EXPECT_EQ(CounterDelta(3, 10), std::optional<std::uint64_t>(7));
  EXPECT_EQ(CounterDelta(10, 10), std::optional<std::uint64_t>(0));
  EXPECT_EQ(CounterDelta(121'493, 1), std::nullopt);
}

TEST(LoadAccountingTest, AForeignServersSmallerCountersAreReportedNotWrapped) {
  // The first Stats reply came from this run's server, the last from another framegraphd on the
  // same domain that had counted fewer transforms: unsigned subtraction used to print
  // "received 18446744073709429123".
  const ServerCounters before{"aaaa", 121'493, 0};
  const ServerCounters after{"aaaa", 1'000, 0};
  const TransformAccount a = AccountTransforms(6'300, before, after);
  EXPECT_FALSE(a.consistent);
  EXPECT_EQ(a.received, 0u);
  EXPECT_EQ(a.dropped, 0u);
  EXPECT_EQ(a.lost, 6'300);
  EXPECT_NE(a.why.find("went backwards"), std::string::npos) << a.why;
  EXPECT_TRUE(a.Settled(6'300));  // waiting longer cannot help
}

TEST(LoadAccountingTest, AChangedServerIdIsInconsistentEvenWhenCountersGrew) {
  const TransformAccount a = AccountTransforms(100, {"aaaa", 5, 0}, {"bbbb", 500, 0});
  EXPECT_FALSE(a.consistent);
  EXPECT_NE(a.why.find("the server changed"), std::string::npos) << a.why;
}

TEST(LoadAccountingTest, LostIsSignedAndCannotOverflow) {
  TransformAccount a = AccountTransforms(100, {"s", 10, 2}, {"s", 100, 7});
  EXPECT_TRUE(a.consistent);
  EXPECT_EQ(a.received, 90u);
  EXPECT_EQ(a.dropped, 5u);
  EXPECT_EQ(a.lost, 5);
  EXPECT_FALSE(a.Settled(100));
  a = AccountTransforms(100, {"s", 0, 0}, {"s", 150, 0});  // another publisher fed the server
  EXPECT_EQ(a.lost, -50);
  constexpr auto kMax = std::numeric_limits<std::uint64_t>::max();
  a = AccountTransforms(kMax, {"s", 0, 0}, {"s", kMax, kMax});
  EXPECT_TRUE(a.consistent);
  EXPECT_EQ(a.lost, 0);  // both sides clamp to INT64_MAX
  a = AccountTransforms(0, {"s", 0, 0}, {"s", kMax, 0});
  EXPECT_EQ(a.lost, -std::numeric_limits<std::int64_t>::max());
}

// ---- the worker handshake ---------------------------------------------------------------------
ClientResult SampleResult() {
  ClientResult r;
  r.counts.requests = 3;
  r.counts.ops = 40;
  r.counts.ok = 2;
  r.counts.wrong = 1;
  r.counts.errors = 4;
  r.counts.timeouts = 5;
  r.counts.foreign = 6;
  r.counts.late = 7;
  r.counts.throttled = 8;
  r.counts.connect_failures = 9;
  r.counts.behind = 10;
  r.counts.first_send_ns = -11;
  r.counts.last_reply_ns = 1'234'567'890'123;
  r.latency_ns = {1, 2, 4'000'000'000u};
  r.samples_of_failures = {"f1 <- f2: off by 1", "", "a\nb"};
  return r;
}

void ExpectSame(const ClientResult& a, const ClientResult& b) {
  const Counts &x = a.counts, &y = b.counts;
  EXPECT_EQ(x.requests, y.requests);
  EXPECT_EQ(x.ops, y.ops);
  EXPECT_EQ(x.ok, y.ok);
  EXPECT_EQ(x.wrong, y.wrong);
  EXPECT_EQ(x.errors, y.errors);
  EXPECT_EQ(x.timeouts, y.timeouts);
  EXPECT_EQ(x.foreign, y.foreign);
  EXPECT_EQ(x.late, y.late);
  EXPECT_EQ(x.throttled, y.throttled);
  EXPECT_EQ(x.connect_failures, y.connect_failures);
  EXPECT_EQ(x.behind, y.behind);
  EXPECT_EQ(x.first_send_ns, y.first_send_ns);
  EXPECT_EQ(x.last_reply_ns, y.last_reply_ns);
  EXPECT_EQ(a.latency_ns, b.latency_ns);
  EXPECT_EQ(a.samples_of_failures, b.samples_of_failures);
}

TEST(LoadWorkerTest, ResultsRoundTrip) {
  const ClientResult r = SampleResult();
  ClientResult back;
  ASSERT_TRUE(DecodeResult(EncodeResult(r), &back));
  ExpectSame(r, back);
  ASSERT_TRUE(DecodeResult(EncodeResult(ClientResult{}), &back));
  EXPECT_TRUE(back.latency_ns.empty());
}

TEST(LoadWorkerTest, MalformedResultsAreRefused) {
  const std::string good = EncodeResult(SampleResult());
  ClientResult out;
  for (std::size_t cut = 0; cut < good.size(); ++cut) {
    EXPECT_FALSE(DecodeResult(std::string_view(good).substr(0, cut), &out)) << "cut at " << cut;
  }
  std::string bad_magic = good;
  bad_magic[8] = 'X';
  EXPECT_FALSE(DecodeResult(bad_magic, &out));
  EXPECT_FALSE(DecodeResult(good + "x", &out));  // the length prefix no longer matches
  // A sample count far larger than the bytes that follow.
  std::string huge = EncodeResult(ClientResult{});
  const std::size_t n_at = 8 + 4 + 11 * 8 + 2 * 8;  // length, magic, 11 counters, 2 stamps
  huge[n_at + 7] = 0x7f;
  EXPECT_FALSE(DecodeResult(huge, &out));
}

TEST(LoadWorkerTest, PhaseLinesRoundTripAndBadOnesAreRefused) {
  const Phase p{123, 456, 7};
  const auto back = DecodePhase(EncodePhase(p));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->start_ns, 123);
  EXPECT_EQ(back->end_ns, 456);
  EXPECT_EQ(back->max_requests, 7);
  for (const char* bad : {"", "1 2\n", "1 2 3", "1 2 3 4\n", "5 4 0\n", "1 2 -1\n", "a b c\n", "1 2 3\nx"}) {
    EXPECT_FALSE(DecodePhase(bad)) << bad;
  }
}

// The parent's side against a scripted worker: ready, one phase, its result, a clean exit.
TEST(LoadWorkerTest, ParentSideFollowsTheHandshake) {
  char dir_template[] = "/tmp/framegraph-load-test.XXXXXX";
  ASSERT_NE(mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  const std::string frame_path = dir + "/frame.bin";
  const ClientResult sent = SampleResult();
  {
    std::ofstream f(frame_path, std::ios::binary);
    f << EncodeResult(sent);
  }
  // Says ready, checks the phase line it is given, answers with the frame, then waits for EOF.
  const std::string script = "printf R; read -r line; [ \"$line\" = '10 20 3' ] || exit 3; cat '" + frame_path +
                             "'; while read -r more; do :; done; exit 0";
  {
    WorkerProcess w({"/bin/sh", "-c", script});
    ASSERT_TRUE(w.WaitReady());
    ASSERT_TRUE(w.Go(Phase{10, 20, 3}));
    ClientResult got;
    ASSERT_TRUE(w.Collect(&got));
    ExpectSame(sent, got);
    EXPECT_TRUE(w.Finish());
  }
  {
    // A worker that dies instead of answering: Collect and Finish say so.
    WorkerProcess w({"/bin/sh", "-c", "printf R; read -r line; exit 5"});
    ASSERT_TRUE(w.WaitReady());
    ASSERT_TRUE(w.Go(Phase{1, 2, 0}));
    ClientResult got;
    EXPECT_FALSE(w.Collect(&got));
    EXPECT_FALSE(w.Finish());
  }
  {
    // One that never becomes ready.
    WorkerProcess w({"/bin/sh", "-c", "exit 0"});
    EXPECT_FALSE(w.WaitReady());
  }
  std::remove(frame_path.c_str());
  rmdir(dir.c_str());
}

// ---- options ----------------------------------------------------------------------------------
Options Parse(std::vector<std::string> args, std::string* error = nullptr) {
  Options o;
  CLI::App app;
  AddOptions(app, o);
  std::reverse(args.begin(), args.end());  // CLI11 takes them last first
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    if (error != nullptr) *error = e.what();
  }
  return o;
}

TEST(LoadOptionsTest, EnumOptionsMapTheirNamesAndRefuseOthers) {
  const Options o = Parse({"--server", "connect", "--client-mode", "threads", "--api", "callback", "--mix",
                           "lookup-interp", "--pipeline", "4"});
  EXPECT_EQ(o.server, ServerMode::kConnect);
  EXPECT_EQ(o.client_mode, ClientMode::kThreads);
  EXPECT_EQ(o.api, Api::kCallback);
  EXPECT_EQ(o.mix, Mix::kLookupInterp);
  for (const char* flag : {"--server", "--client-mode", "--api", "--mix"}) {
    std::string error;
    Parse({flag, "bogus"}, &error);
    EXPECT_NE(error.find("bogus"), std::string::npos) << flag << ": " << error;
  }
  EXPECT_EQ(ToString(Mix::kLookupInterp), "lookup-interp");
  EXPECT_EQ(ToString(ClientMode::kProcesses), "processes");
}

TEST(LoadOptionsTest, ValidateRefusesInconsistentCombinations) {
  EXPECT_EQ(Validate(Options{}), "");
  Options o;
  o.pipeline = 4;
  EXPECT_NE(Validate(o).find("needs --api callback"), std::string::npos);
  o = Options{};
  o.api = Api::kCallback;
  o.rate_hz = 10;
  EXPECT_NE(Validate(o).find("--rate paces blocking calls"), std::string::npos);
  o = Options{};
  o.frames = 0;
  EXPECT_NE(Validate(o).find("needs --frames >= 1"), std::string::npos);
  o.mix = Mix::kConvert;
  EXPECT_EQ(Validate(o), "");
  o = Options{};
  o.server = ServerMode::kConnect;
  o.server_cpus = "0";
  EXPECT_NE(Validate(o).find("--server-cpus"), std::string::npos);
  o = Options{};
  o.flooder.enabled = true;
  o.requests = 100;
  EXPECT_NE(Validate(o).find("--flooder"), std::string::npos);
}

TEST(LoadOptionsTest, WorkerArgsCarryTheRequestSettings) {
  Options o = Parse({"--mix", "batch", "--batch-size", "32", "--api", "callback", "--pipeline", "3", "--frames", "7",
                     "--depth", "2", "--seed", "99", "--timeout-ms", "1234", "--cyclone-config", "x.xml"});
  o.domain = 42;
  o.t0_ns = kT0;
  std::vector<std::string> args = WorkerArgs("self", o, 5, 1, false);
  args.erase(args.begin());
  const Options w = Parse(args);
  EXPECT_EQ(w.server, ServerMode::kConnect);
  EXPECT_EQ(w.domain, 42);
  EXPECT_EQ(w.mix, Mix::kBatch);
  EXPECT_EQ(w.batch_size, 32);
  EXPECT_EQ(w.api, Api::kCallback);
  EXPECT_EQ(w.pipeline, 3);
  EXPECT_EQ(w.frames, 7);
  EXPECT_EQ(w.depth, 2);
  EXPECT_EQ(w.seed, 99u);
  EXPECT_EQ(w.timeout_ms, 1234);
  EXPECT_EQ(w.cyclone_config, "x.xml");
  EXPECT_EQ(w.t0_ns, kT0);
  EXPECT_EQ(w.worker_first, 5);
  EXPECT_EQ(w.worker_count, 1);
  EXPECT_FALSE(w.worker_flooder);
  // The flooder's worker gets the flooder's settings, beyond --pipeline's range.
  o.flooder = {true, 1, 256, 7};
  args = WorkerArgs("self", o, 0, 1, true);
  args.erase(args.begin());
  const Options f = Parse(args);
  EXPECT_TRUE(f.worker_flooder);
  EXPECT_EQ(f.flooder.nice, 7);
  const Options applied = FlooderClientOptions(f);
  EXPECT_EQ(applied.mix, Mix::kLookup);
  EXPECT_EQ(applied.api, Api::kCallback);
  EXPECT_EQ(applied.pipeline, 256);
}

// ---- report -----------------------------------------------------------------------------------
std::vector<std::string> Keys(const nlohmann::ordered_json& j) {
  std::vector<std::string> keys;
  for (const auto& item : j.items()) keys.push_back(item.key());
  return keys;
}

// The keys compare.sh's report.py and earlier consumers read, in framegraph-load's historical order.
TEST(LoadReportTest, JsonKeepsTheHistoricalKeys) {
  RunReport r;
  const nlohmann::ordered_json j = ToJson(r);
  EXPECT_EQ(Keys(j), (std::vector<std::string>{
                         "clients", "client_mode", "api", "pipeline", "server_cpus", "client_cpus", "mix", "batch_size",
                         "frames", "publish_hz", "rate_hz", "requests", "ops", "ok", "wrong", "errors", "timeouts",
                         "foreign_replies", "late_replies", "throttled_sends", "connect_failures", "duration_s",
                         "throughput_rps", "ops_per_s", "latency_us", "publisher", "server", "load_cpu_s", "machine",
                         "failures", "behind_publisher"}));
  EXPECT_EQ(Keys(j["latency_us"]), (std::vector<std::string>{"p50", "p90", "p99", "p999", "max", "mean"}));
  EXPECT_EQ(Keys(j["publisher"]), (std::vector<std::string>{"transforms_sent", "samples", "late_ticks", "send_errors",
                                                            "active_s", "transforms_per_s"}));
  EXPECT_EQ(Keys(j["server"]),
            (std::vector<std::string>{"healthy", "cpu_s", "cpu_s_during_run", "peak_rss_kb", "transforms_received",
                                      "dropped_samples", "lost_samples", "errors", "counters_consistent"}));
  EXPECT_EQ(Keys(j["load_cpu_s"]), (std::vector<std::string>{"self", "children", "process_total"}));
  EXPECT_EQ(Keys(j["machine"]), (std::vector<std::string>{"busy_cores", "cpu_us_per_request"}));
  EXPECT_EQ(j["client_mode"], "processes");
}

TEST(LoadReportTest, FairnessSeparatesTheFlooderFromTheNormalClients) {
  RunReport r;
  r.options.flooder = {true, 4096, 4};
  FairnessReport f;
  f.flooder = r.options.flooder;
  f.phase_s = 5;
  ClientResult unloaded, loaded, flood;
  unloaded.latency_ns = {100'000, 200'000};
  loaded.latency_ns = {300'000, 600'000};
  flood.latency_ns = {9'000'000};
  f.unloaded = Summarise(unloaded);
  f.loaded = Summarise(loaded);
  f.flooder_client = Summarise(flood);
  r.fairness = f;
  const nlohmann::ordered_json j = ToJson(r);
  ASSERT_TRUE(j.contains("fairness"));
  const auto& fj = j["fairness"];
  EXPECT_EQ(Keys(fj), (std::vector<std::string>{"flooder", "phase_s", "unloaded", "loaded", "flooder_client",
                                                "p99_loaded_over_unloaded"}));
  EXPECT_DOUBLE_EQ(fj["unloaded"]["latency_us"]["p99"].get<double>(), 200);
  EXPECT_DOUBLE_EQ(fj["loaded"]["latency_us"]["p99"].get<double>(), 600);
  EXPECT_DOUBLE_EQ(fj["flooder_client"]["latency_us"]["p50"].get<double>(), 9000);
  EXPECT_DOUBLE_EQ(fj["p99_loaded_over_unloaded"].get<double>(), 3);
  EXPECT_FALSE(ToJson(RunReport{}).contains("fairness"));
}

TEST(LoadReportTest, PercentilesAreNearestRank) {
  std::vector<std::uint32_t> v;
  for (std::uint32_t i = 1; i <= 1000; ++i) v.push_back(i * 1000);  // 1..1000 µs, shuffled below
  std::reverse(v.begin(), v.end());
  const Percentiles p = ComputePercentiles(v);
  EXPECT_DOUBLE_EQ(p.p50, 500);
  EXPECT_DOUBLE_EQ(p.p90, 900);
  EXPECT_DOUBLE_EQ(p.p99, 990);
  EXPECT_DOUBLE_EQ(p.p999, 999);
  EXPECT_DOUBLE_EQ(p.max, 1000);
  EXPECT_DOUBLE_EQ(p.mean, 500.5);
  EXPECT_DOUBLE_EQ(ComputePercentiles({}).p99, 0);
}

TEST(LoadReportTest, CheckFailsOnInconsistentServerCounters) {
  RunReport r;
  r.all.counts.requests = r.all.counts.ok = 10;
  r.server.healthy = true;
  EXPECT_TRUE(Passed(r));
  r.server.transforms = AccountTransforms(10, {"a", 100, 0}, {"a", 5, 0});
  EXPECT_FALSE(Passed(r));
  r.server.transforms = AccountTransforms(10, {"a", 0, 0}, {"a", 9, 0});
  EXPECT_FALSE(Passed(r));  // one transform lost
  r.server.transforms = AccountTransforms(10, {"a", 0, 0}, {"a", 10, 0});
  EXPECT_TRUE(Passed(r));
  r.all.counts.foreign = 1;
  EXPECT_FALSE(Passed(r));
}

TEST(LoadReportTest, UpToHalfTheRequestsBehindThePublisherPassMoreDoNot) {
  RunReport r;
  r.server.healthy = true;
  r.all.counts.requests = 100;
  r.all.counts.ok = 50;
  r.all.counts.behind = 50;
  EXPECT_TRUE(Passed(r));
  r.all.counts.ok = 49;
  r.all.counts.behind = 51;
  EXPECT_FALSE(Passed(r));
  r.all.counts.ok = 91;
  r.all.counts.behind = 9;  // the two-suites run of 2026-12-18: 86 of 967
  EXPECT_TRUE(Passed(r));
  r.all.counts.ok = 90;
  r.all.counts.behind = 9;
  EXPECT_FALSE(Passed(r));  // one request neither right nor behind
}

}  // namespace
}  // namespace framegraph::load
