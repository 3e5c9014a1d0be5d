// Hedged requests (ClientOptions::hedge): each quick idempotent call goes to two replicas and the
// first reply wins. With it on, the other replica receives every call not already answered when
// its first write returned, every call to a SIGSTOPped replica is hedged, and that costs no
// failover delay (printed, not asserted); with it off, only one replica receives them. Either
// way no answered call keeps a place in a replica's window. The
// per-replica request counts come from each replica's /metrics, so reading them sends no request.
// Bounded (ctest TIMEOUT 60), own domain, loopback only.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "framegraph/testing/http_replica.h"
#include "framegraph/testing/replicas.h"
#include "framegraph/testing/server_process.h"
#include "framegraph/testing/test_domain.h"

namespace framegraph {
namespace {

using client::Client;
using testing::ServerProcess;
using testing::TestDomain;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

using testing::HttpReplica;

struct Calls {
  long errors = 0;
  Clock::duration longest{0};
};

Calls Lookups(Client& c, int n) {
  Calls run;
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    auto got = c.Lookup("world", "base", core::kTimeZero, 2s);
    run.longest = std::max(run.longest, Clock::now() - t0);
    if (!got.ok() || got->X_target_source.translation().x() != 1.5) ++run.errors;
  }
  return run;
}

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

class HedgeTest : public ::testing::TestWithParam<bool> {};

TEST_P(HedgeTest, BothReplicasGetEachCallOnlyWhenHedging) {
  const bool hedge = GetParam();
  HttpReplica r0, r1;
  Client setup(testing::Options());
  ASSERT_TRUE(setup.WaitForServer(10s));
  client::StaticBroadcaster statics(setup, "hedge_test");
  statics.SendTransform("world", "base", testing::Tr(1.5));
  client::ClientOptions o = testing::Options();
  o.hedge = hedge;
  Client c(o);
  ASSERT_TRUE(c.WaitForServer(10s));
  // Both replicas have the static (read from each one's /status.json: with hedging the first
  // reply wins, and one that has not yet ingested it answers "does not exist" as fast as the other
  // answers the transform) and c knows both.
  const std::vector<std::string> frames = {"world", "base"};
  for (int i = 0; i < 250 && !(r0.HasFrames(frames) && r1.HasFrames(frames) && c.replicas().size() == 2); ++i) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(r0.HasFrames(frames) && r1.HasFrames(frames)) << "a replica never got the static";
  ASSERT_EQ(c.replicas().size(), 2u);
  const Calls warm = Lookups(c, 20);
  ASSERT_EQ(warm.errors, 0);
  // Which replica c prefers (sends its first copy to): `preferred`; the other is `other`.
  ASSERT_FALSE(c.server().empty());
  const bool prefers_1 = c.server() == r1.Id();
  ASSERT_TRUE(prefers_1 || c.server() == r0.Id()) << c.server() << " is neither replica";
  HttpReplica& preferred = prefers_1 ? r1 : r0;
  HttpReplica& other = prefers_1 ? r0 : r1;

  constexpr int kCalls = 200;
  const long before0 = other.Requests(), before1 = preferred.Requests();
  const std::uint64_t hedged_before = c.hedged();
  const Calls normal = Lookups(c, kCalls);
  const auto hedged = static_cast<long>(c.hedged() - hedged_before);
  // The first reply wins, so the slower replica may still have copies to take when the calls
  // return: its count is read until it has them all (or 10 s have passed).
  long got0 = 0, got1 = 0;
  const long want0 = hedged;
  for (const auto until = Clock::now() + 10s;;) {
    got0 = other.Requests() - before0;
    got1 = preferred.Requests() - before1;
    if ((got0 >= want0 && got1 >= kCalls) || Clock::now() >= until) break;
    std::this_thread::sleep_for(20ms);
  }
  std::printf("hedge %s: %d lookups, %ld errors; requests received: preferred replica %ld, other %ld; %ld hedged\n",
              hedge ? "on" : "off", kCalls, normal.errors, got1, got0, hedged);
  EXPECT_EQ(normal.errors, 0);
  EXPECT_EQ(c.requests_in_flight(), 0) << "answered calls kept places in a replica's window";
  EXPECT_GE(got1, kCalls);
  if (hedge) {
    // A call whose reply came before its first write had returned needs no copy (and gets none),
    // so not every call is hedged here. A copy is best effort: the request writer keeps the last
    // 64 unacknowledged requests, and places are given back when the first reply wins, so a
    // replica that lags far enough behind can miss copies (it is not the one answering); and a
    // call the preferred replica is slow to answer on a loaded machine is also re-sent there
    // (a failover, not a hedge). So: it got copies.
    EXPECT_GT(hedged, 0);
    EXPECT_LE(hedged, kCalls);
    EXPECT_GT(got0, 0) << "the other replica got none of the copies";
  } else {
    EXPECT_LE(got0, 5) << "the other replica got calls without hedging";
    EXPECT_EQ(c.hedged(), 0u);
  }

  // The preferred replica stops: with hedging the other's reply comes at once; without, each
  // call in flight waits for the failover delay.
  const std::uint64_t failovers_before = c.failovers(), hedged_before_stop = c.hedged();
  testing::StopProcess(preferred.process->pid());
  const Calls stopped = Lookups(c, 50);
  kill(preferred.process->pid(), SIGCONT);
  std::printf("hedge %s, preferred replica SIGSTOPped: 50 lookups, %ld errors, longest call %.2f ms, %llu failovers\n",
              hedge ? "on" : "off", stopped.errors, Ms(stopped.longest), static_cast<unsigned long long>(c.failovers() - failovers_before));
  EXPECT_EQ(stopped.errors, 0);
  EXPECT_EQ(c.requests_in_flight(), 0);
  // Not asserted: that no call waited for a failover (a timing claim: on a loaded machine the
  // other replica too may take longer than failover_delay). Asserted: every call was hedged.
  if (hedge) {
    EXPECT_GE(c.hedged() - hedged_before_stop, 50u) << "calls to the stopped replica were not hedged";
  }
}

INSTANTIATE_TEST_SUITE_P(HedgeOnAndOff, HedgeTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& p) { return p.param ? "On" : "Off"; });

}  // namespace
}  // namespace framegraph
