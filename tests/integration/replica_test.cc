// Replicas (issue 13 §1-§3): each request is answered by one replica only; a set accepted by one
// replica reaches the others before it is acknowledged; a replica that starts late catches up
// from any survivor. Real framegraphd processes on loopback, one claimed domain per test.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/client.h"
#include "framegraph/testing/replicas.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/testing/server_process.h"

namespace framegraph {
namespace {

using client::Client;
using testing::PinTo;
using testing::ServerProcess;
using testing::TestDomain;
using namespace std::chrono_literals;

using testing::Options;
using testing::Tr;

std::uint64_t Requests(Client& c) {
  auto s = c.Stats(5s);
  return s.ok() ? s->requests_total : 0;
}

/// Polls the lookup (the replica ingests a replicated sample on its listener, a moment after it
/// acknowledged it) for up to `timeout`.
core::Result<core::StampedTransform> LookupSoon(Client& c, const std::string& target, const std::string& source,
                                                core::TimePoint t, std::chrono::milliseconds timeout = 3000ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    auto r = c.Lookup(target, source, t, 2s);
    if (r.ok() || std::chrono::steady_clock::now() > deadline) return r;
    std::this_thread::sleep_for(20ms);
  }
}

TEST(ReplicaTest, EachRequestIsAnsweredByOneReplicaOnly) {
  ServerProcess s0(TestDomain()), s1(TestDomain());
  Client c1(Options()), c0(Options());
  ASSERT_TRUE(c1.WaitForServer(10s));
  ASSERT_TRUE(c0.WaitForServer(10s));
  const std::string id1 = PinTo({&c1}, s0);  // c1 talks to s1
  const std::string id0 = PinTo({&c0}, s1);  // c0 talks to s0
  ASSERT_FALSE(id1.empty());
  ASSERT_FALSE(id0.empty());
  ASSERT_NE(id0, id1);
  std::this_thread::sleep_for(300ms);  // the stopped replicas' late answers to the pinning calls
  const std::uint64_t late_before = c1.late_replies(), failovers_before = c1.failovers();
  const std::uint64_t base1 = Requests(c1), base0 = Requests(c0);
  constexpr int kCalls = 1000;
  // can_transform of unknown frames: answered (not a ping, whose duplicate would not be counted late).
  for (int i = 0; i < kCalls; ++i) ASSERT_TRUE(c1.CanTransform("world", "nowhere", core::kTimeZero, 2s).ok());
  const std::uint64_t failovers = c1.failovers() - failovers_before;
  // A second answer to any request would arrive as a late reply (the first one completed the
  // call): with both replicas answering, there would be about kCalls of them. A failover (the
  // machine is shared: a 100 ms stall of the replica can cause one) re-sends one call, whose
  // original may then be answered late as well.
  EXPECT_LE(c1.late_replies() - late_before, failovers) << "a second answer arrived for some request";
  if (failovers == 0) {
    // c1 stayed with s1: every call reached s1, and s0 saw only c0's own stats calls.
    const std::uint64_t after1 = Requests(c1), after0 = Requests(c0);
    EXPECT_GE(after1 - base1, static_cast<std::uint64_t>(kCalls));
    EXPECT_LE(after0 - base0, 3u) << "the other replica received " << (after0 - base0) << " requests";
  } else {
    std::printf("(%llu failovers during the calls: the per-replica request counts are not compared)\n",
                static_cast<unsigned long long>(failovers));
  }
}

TEST(ReplicaTest, ASetReachesEveryReplicaBeforeItIsAcknowledged) {
  ServerProcess s0(TestDomain()), s1(TestDomain());
  Client c1(Options()), c0(Options());
  ASSERT_TRUE(c1.WaitForServer(10s));
  ASSERT_TRUE(c0.WaitForServer(10s));
  ASSERT_FALSE(PinTo({&c1}, s0).empty());
  ASSERT_FALSE(PinTo({&c0}, s1).empty());
  ASSERT_NE(c0.server(), c1.server());
  ASSERT_TRUE(c1.Set("world", "mount", core::kTimeZero, Tr(0.5), true, 5s));
  ASSERT_TRUE(c1.Set("world", "base", core::FromSeconds(100), Tr(2), false, 5s));
  auto mount = LookupSoon(c0, "world", "mount", core::kTimeZero);
  ASSERT_TRUE(mount.ok()) << mount.error().message;
  EXPECT_EQ(mount->X_target_source.translation().x(), 0.5);
  auto base = LookupSoon(c0, "world", "base", core::FromSeconds(100));
  ASSERT_TRUE(base.ok()) << base.error().message;
  EXPECT_EQ(base->X_target_source.translation().x(), 2);
  // Converged: both replicas list the same frames.
  auto f0 = c0.ListFrames(2s), f1 = c1.ListFrames(2s);
  ASSERT_TRUE(f0.ok());
  ASSERT_TRUE(f1.ok());
  std::vector<std::string> n0, n1;
  for (const auto& f : *f0) n0.push_back(f.name);
  for (const auto& f : *f1) n1.push_back(f.name);
  std::sort(n0.begin(), n0.end());
  std::sort(n1.begin(), n1.end());
  EXPECT_EQ(n0, n1);
}

TEST(ReplicaTest, AnAcknowledgedSetSurvivesKill9OfItsReplicaThroughReplication) {
  ServerProcess s0(TestDomain()), s1(TestDomain());  // no snapshot: replication alone
  Client c(Options());
  ASSERT_TRUE(c.WaitForServer(10s));
  ASSERT_FALSE(PinTo({&c}, s0).empty());  // c talks to s1
  // No warm-up: a replica serves only once its replication writers have matched every replica it
  // has discovered (server/catch_up.h), so a set it acknowledges reaches s0 (before readiness, a
  // set acknowledged by s1 before s1 had matched s0 reached s0 by luck: failed 1 run in 4).
  ASSERT_TRUE(c.Set("world", "mount", core::kTimeZero, Tr(0.25), true, 5s));
  ASSERT_TRUE(c.Set("world", "base", core::FromSeconds(100), Tr(3), false, 5s));
  s1.Kill();  // right after the acks: only what reached s0 counts
  auto mount = LookupSoon(c, "world", "mount", core::kTimeZero);
  ASSERT_TRUE(mount.ok()) << mount.error().message;
  EXPECT_EQ(mount->X_target_source.translation().x(), 0.25);
  auto base = c.Lookup("world", "base", core::FromSeconds(100), 2s);
  ASSERT_TRUE(base.ok()) << base.error().message;
  EXPECT_EQ(base->X_target_source.translation().x(), 3);
  EXPECT_GE(c.failovers(), 1u);
}

TEST(ReplicaTest, ALateJoinerCatchesUpStaticsFromAnySurvivor) {
  auto first = std::make_unique<ServerProcess>(TestDomain());
  Client c(Options());
  ASSERT_TRUE(c.WaitForServer(10s));
  ASSERT_TRUE(c.Set("world", "mount", core::kTimeZero, Tr(0.75), true, 5s));
  ASSERT_TRUE(c.Set("mount", "camera", core::kTimeZero, Tr(0.125), true, 5s));
  // A second replica starts after the sets, and catches up from the first ...
  auto second = std::make_unique<ServerProcess>(TestDomain());
  Client probe(Options());
  ASSERT_TRUE(probe.WaitForServer(10s));
  ASSERT_FALSE(PinTo({&probe}, *first).empty());  // probe talks to the second
  auto caught = LookupSoon(probe, "world", "camera", core::kTimeZero, 5000ms);
  ASSERT_TRUE(caught.ok()) << caught.error().message;
  EXPECT_DOUBLE_EQ(caught->X_target_source.translation().x(), 0.875);
  // ... and after the first has died, a third catches up from the second alone.
  first->Kill();
  first.reset();
  auto third = std::make_unique<ServerProcess>(TestDomain());
  Client late(Options());
  ASSERT_TRUE(late.WaitForServer(10s));
  ASSERT_FALSE(PinTo({&late}, *second).empty());  // late talks to the third
  auto from_third = LookupSoon(late, "world", "camera", core::kTimeZero, 5000ms);
  ASSERT_TRUE(from_third.ok()) << from_third.error().message;
  EXPECT_DOUBLE_EQ(from_third->X_target_source.translation().x(), 0.875);
}

}  // namespace
}  // namespace framegraph
