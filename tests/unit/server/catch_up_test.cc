// When a starting replica begins to serve (catch_up.h): the rule alone, without DDS.
#include "framegraph/server/catch_up.h"

#include <gtest/gtest.h>

namespace framegraph::server {
namespace {

using namespace std::chrono_literals;

/// A serving peer that listed `listed` frames, `missing` of which are not here yet.
PeerState Serving(bool reached, std::size_t listed, std::size_t missing) {
  PeerState p{"serving", reached, true, std::vector<std::string>(listed, "f"), missing};
  return p;
}
PeerState Starting(bool reached) { return PeerState{"starting", reached, false, std::nullopt, 0}; }

TEST(CatchUpTest, ALoneReplicaServesOnceTheDiscoveryWindowHasPassed) {
  const CatchUpOptions o;
  EXPECT_EQ(DecideCatchUp(0ms, {}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(o.discovery - 1ms, {}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(o.discovery, {}, o), CatchUpVerdict::kAlone);
}

TEST(CatchUpTest, AServingPeerIsWaitedForUntilItsFramesAreHereAndItIsReached) {
  const CatchUpOptions o;
  // Found at once: no need to wait for the discovery window once caught up.
  EXPECT_EQ(DecideCatchUp(10ms, {Serving(true, 4, 1)}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(10ms, {Serving(true, 4, 0)}, o), CatchUpVerdict::kCaughtUp);
  // Not answered the frames request yet.
  PeerState unanswered = Serving(true, 0, 0);
  unanswered.frames.reset();
  EXPECT_EQ(DecideCatchUp(o.discovery, {unanswered}, o), CatchUpVerdict::kWait);
  // Every frame, but the replication writers have not matched its readers yet: a set would miss it.
  EXPECT_EQ(DecideCatchUp(10ms, {Serving(false, 4, 0)}, o), CatchUpVerdict::kWait);
  // Every serving peer counts.
  EXPECT_EQ(DecideCatchUp(10ms, {Serving(true, 4, 0), Serving(true, 6, 2)}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(10ms, {Serving(true, 4, 0), Starting(false)}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(10ms, {Serving(true, 4, 0), Starting(true)}, o), CatchUpVerdict::kCaughtUp);
}

TEST(CatchUpTest, PeersStartingTooAreReachedThenTheDiscoveryWindowDecides) {
  const CatchUpOptions o;
  EXPECT_EQ(DecideCatchUp(o.discovery, {Starting(false)}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(o.discovery - 1ms, {Starting(true)}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(o.discovery, {Starting(true)}, o), CatchUpVerdict::kAlone);
}

TEST(CatchUpTest, TheCatchUpWindowEndsEveryWait) {
  CatchUpOptions o;
  o.max_wait = 500ms;
  EXPECT_EQ(DecideCatchUp(499ms, {Serving(false, 9, 9)}, o), CatchUpVerdict::kWait);
  EXPECT_EQ(DecideCatchUp(500ms, {Serving(false, 9, 9)}, o), CatchUpVerdict::kGaveUp);
  // 0 for both: serve at once, as before readiness existed.
  EXPECT_EQ(DecideCatchUp(0ms, {}, CatchUpOptions{0ms, 0ms}), CatchUpVerdict::kGaveUp);
}

}  // namespace
}  // namespace framegraph::server
