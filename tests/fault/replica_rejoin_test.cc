// Issue 13, "Done when": each replica killed in turn, with a restart in between. Two replicas, one
// client looking up back to back; kill -9 of replica A, A restarted and caught up (service
// statics from B, the dynamic transform from its publisher) and discovered by the client, then
// kill -9 of replica B. The client must see no error and no wrong reply; the restarted A takes the
// load (the rejoin). Printed, not asserted (shared machine): the longest gap between replies and
// each replica's CPU per phase. Bounded (ctest TIMEOUT 60), own claimed domain, loopback only.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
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

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

using Replica = testing::HttpReplica;

/// Polls `ok` every 20 ms until true or `timeout`.
template <typename F>
bool Eventually(F ok, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (ok()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return ok();
}

/// Frames: W world, M mount, C camera (service statics, replicated), B base (dynamic, from a
/// publisher in this process every 20 ms, silent while `silent_until` is ahead). Two replicas A and
/// B hold them all, and the client `c` talks to A (B stopped while it made its first call).
struct TwoReplicas {
  std::unique_ptr<Replica> a = std::make_unique<Replica>();
  Replica b;
  Client setter{testing::Options()};
  std::atomic<Clock::rep> silent_until{0};
  std::unique_ptr<client::Broadcaster> tf;
  std::unique_ptr<testing::Repeating> publisher;
  Client c{testing::Options()};
  std::string id_a, id_b;
  const std::vector<std::string> all_frames = {"world", "mount", "camera", "base"};

  /// The statics, the publisher, the pinning; ASSERT_NO_FATAL_FAILURE it.
  void SetUp() {
    ASSERT_TRUE(setter.WaitForServer(10s));
    ASSERT_TRUE(setter.Set("world", "mount", core::kTimeZero, testing::Tr(0.75), true, 5s));
    ASSERT_TRUE(setter.Set("mount", "camera", core::kTimeZero, testing::Tr(0.125), true, 5s));
    tf = std::make_unique<client::Broadcaster>(setter, "rejoin_test");
    publisher = std::make_unique<testing::Repeating>(20ms, [this] {
      if (Clock::now().time_since_epoch().count() < silent_until.load()) return;
      tf->SendTransform("world", "base",
                        std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now()),
                        testing::Tr(1.5));
    });
    ASSERT_TRUE(Eventually([&] { return a->HasFrames(all_frames) && b.HasFrames(all_frames); }, 10000ms));
    ASSERT_TRUE(c.WaitForServer(10s));
    id_a = testing::PinTo({&c}, *b.process);
    id_b = b.Id();
    ASSERT_FALSE(id_a.empty());
    ASSERT_FALSE(id_b.empty());
    ASSERT_EQ(id_a, a->Id());
    ASSERT_TRUE(Eventually([&] { return c.replicas().size() == 2; }, 5000ms));
  }
  ~TwoReplicas() { publisher.reset(); }  // before the broadcaster it uses
};

/// `c` looks up X_BC = X_WB⁻¹ · X_WM · X_MC back to back on a thread of its own until Stop() (or
/// destruction), counting errors, "unknown frame" errors, wrong answers, the longest call and the
/// longest gap between replies.
class Load {
 public:
  explicit Load(Client& c)
      : thread_([this, &c] {
          Clock::time_point last_reply = Clock::now();
          while (running_.load()) {
            const auto t0 = Clock::now();
            auto got = c.Lookup("base", "camera", core::kTimeZero, 2s);
            const auto t1 = Clock::now();
            calls.fetch_add(1);
            longest_call_ns.store(std::max<std::int64_t>(longest_call_ns.load(), (t1 - t0).count()));
            if (!got.ok()) {
              if (got.error().code == core::ErrorCode::kLookup) unknown_frame.fetch_add(1);
              if (errors.fetch_add(1) == 0) first_error = got.error().message;
              continue;
            }
            if (std::abs(got->X_target_source.translation().x() - (0.875 - 1.5)) > 1e-9) wrong.fetch_add(1);
            longest_gap_ns.store(std::max<std::int64_t>(longest_gap_ns.load(), (t1 - last_reply).count()));
            last_reply = t1;
          }
        }) {}
  ~Load() { Stop(); }
  void Stop() {
    running_.store(false);
    if (thread_.joinable()) thread_.join();
  }

  std::atomic<long> calls{0}, errors{0}, unknown_frame{0}, wrong{0};
  std::atomic<std::int64_t> longest_gap_ns{0}, longest_call_ns{0};
  std::string first_error;  // read after Stop()

 private:
  std::atomic<bool> running_{true};
  std::thread thread_;  // last: it uses the members above
};

TEST(ReplicaRejoinTest, KillEachReplicaInTurnWithARestartInBetweenGivesNoErrors) {
  TwoReplicas r;
  ASSERT_NO_FATAL_FAILURE(r.SetUp());
  auto& a = r.a;
  Replica& b = r.b;
  Client& c = r.c;
  const std::string id_b = r.id_b;
  const std::vector<std::string>& all_frames = r.all_frames;
  Load load(c);
  std::atomic<long>& calls = load.calls;

  // Phase 1: A answers. CPU of each replica over one second of load.
  double cpu_a = testing::CpuSeconds(a->process->pid()), cpu_b = testing::CpuSeconds(b.process->pid());
  std::this_thread::sleep_for(1000ms);
  const double phase1_a = testing::CpuSeconds(a->process->pid()) - cpu_a;
  const double phase1_b = testing::CpuSeconds(b.process->pid()) - cpu_b;
  const long calls_phase1 = calls.load();

  // Kill A; the client moves to B. Restart A (a new process, a new GUID) and wait until it has
  // caught up (every frame, from B's republished statics and the publisher) and the client has
  // discovered it.
  const auto kill_a = Clock::now();
  a->process->Kill();
  // Restarted at once, while the client still prefers the dead A: a replica serves (and clients
  // can discover it) only once it has caught up (server/catch_up.h), so a client failing over now
  // cannot pick it before its publishers' next dynamic sample (docs/reliability.md, "Readiness").
  a = std::make_unique<Replica>();
  ASSERT_TRUE(Eventually([&] { return c.server() == id_b; }, 5000ms)) << "the client did not move to B";
  const auto moved = Clock::now();
  ASSERT_TRUE(Eventually([&] { return a->HasFrames(all_frames); }, 10000ms)) << "restarted A did not catch up";
  const auto caught_up = Clock::now();
  // The dead A stays matched until its lease ends: wait until the new one is among the client's
  // replicas (three listed, or two once the old lease has run out).
  std::string id_a2;
  ASSERT_TRUE(Eventually([&] { return !(id_a2 = a->Id()).empty(); }, 10000ms)) << "restarted A never got ready";
  ASSERT_TRUE(Eventually(
      [&] {
        const std::vector<std::string> known = c.replicas();
        return std::find(known.begin(), known.end(), id_a2) != known.end();
      },
      10000ms))
      << "the client did not discover the restarted A";
  EXPECT_EQ(c.server(), id_b) << "the client left B";
  const auto discovered = Clock::now();
  std::printf("A killed and restarted at once; the client on B after %.0f ms; the restarted A had every frame %.0f ms "
              "after the kill (from B and the publisher), and was discovered by the client %.0f ms after it\n",
              Ms(moved - kill_a), Ms(caught_up - kill_a), Ms(discovered - kill_a));

  // Phase 2: B answers; the restarted A idles.
  cpu_a = testing::CpuSeconds(a->process->pid());
  cpu_b = testing::CpuSeconds(b.process->pid());
  const long calls_phase2_start = calls.load();
  std::this_thread::sleep_for(1000ms);
  const double phase2_a = testing::CpuSeconds(a->process->pid()) - cpu_a;
  const double phase2_b = testing::CpuSeconds(b.process->pid()) - cpu_b;
  const long calls_phase2 = calls.load() - calls_phase2_start;

  // Kill B: the client must move to the restarted A, which answers from then on.
  b.process->Kill();
  const long calls_at_kill_b = calls.load();
  cpu_a = testing::CpuSeconds(a->process->pid());
  std::this_thread::sleep_for(1500ms);
  const double phase3_a = testing::CpuSeconds(a->process->pid()) - cpu_a;
  const long calls_phase3 = calls.load() - calls_at_kill_b;
  load.Stop();

  std::printf("phase 1 (A answers, 1 s): %ld calls; CPU A %.2f s, B %.2f s\n", calls_phase1, phase1_a, phase1_b);
  std::printf("phase 2 (B answers, 1 s): %ld calls; CPU restarted A %.2f s, B %.2f s\n", calls_phase2, phase2_a,
              phase2_b);
  std::printf("phase 3 (B killed, restarted A answers, 1.5 s): %ld calls; CPU restarted A %.2f s\n", calls_phase3,
              phase3_a);
  std::printf("kill A, restart A, kill B: %ld calls, %ld errors, %ld wrong, longest gap between replies %.1f ms, "
              "longest call %.1f ms, %llu failovers\n",
              calls.load(), load.errors.load(), load.wrong.load(), Ms(Clock::duration(load.longest_gap_ns.load())),
              Ms(Clock::duration(load.longest_call_ns.load())), static_cast<unsigned long long>(c.failovers()));
  EXPECT_EQ(load.errors.load(), 0) << load.first_error;
  EXPECT_EQ(load.wrong.load(), 0);
  EXPECT_GE(c.failovers(), 2u);  // one per kill: the mechanism did the work
  EXPECT_EQ(c.server(), id_a2) << "the restarted A does not take the load after B's kill";
  EXPECT_GT(calls_phase3, 0);
}

// Readiness (issue 13): A is killed and restarted at once, and B is killed as soon as the client
// has discovered the restarted A, as a rolling restart that waits for the new replica to show up
// would. The dynamic frame's publisher is silent for the first kSilence of the restarted A's life
// (a slow publisher: the restarted A cannot have that frame before then). A replica that served
// from its first moment was discovered within milliseconds, took the load at B's kill and answered
// "unknown frame" until the publisher's next sample; one that serves once caught up is discovered
// only when it has every frame B has, so the client sees no error.
TEST(ReplicaRejoinTest, AReplicaRestartedAtOnceIsChosenOnlyOnceItHasCaughtUp) {
  constexpr auto kSilence = 600ms;
  TwoReplicas r;
  ASSERT_NO_FATAL_FAILURE(r.SetUp());
  Client& c = r.c;
  Load load(c);
  std::this_thread::sleep_for(300ms);

  const auto kill_a = Clock::now();
  r.silent_until.store((kill_a + kSilence).time_since_epoch().count());
  r.a->process->Kill();
  r.a = std::make_unique<Replica>();  // at once: the client still prefers the dead A
  // Kill B the moment the client knows the restarted A (the dead A stays listed until its lease).
  const auto known = [&] {
    const std::vector<std::string> ids = c.replicas();
    return std::any_of(ids.begin(), ids.end(), [&](const std::string& id) { return id != r.id_a && id != r.id_b; });
  };
  ASSERT_TRUE(Eventually(known, 10000ms)) << "the client did not discover the restarted A";
  const auto discovered = Clock::now();
  r.b.process->Kill();
  const long calls_at_kill_b = load.calls.load();
  std::this_thread::sleep_for(1500ms);
  load.Stop();
  std::string id_a2;
  ASSERT_TRUE(Eventually([&] { return !(id_a2 = r.a->Id()).empty(); }, 5000ms));

  std::printf("A killed and restarted at once, base silent for %.0f ms: the client discovered the restarted A %.0f ms "
              "after the kill; B killed then. %ld calls, %ld errors (%ld unknown frame), %ld wrong, %llu failovers\n",
              Ms(kSilence), Ms(discovered - kill_a), load.calls.load(), load.errors.load(), load.unknown_frame.load(),
              load.wrong.load(), static_cast<unsigned long long>(c.failovers()));
  EXPECT_EQ(load.errors.load(), 0) << load.first_error;
  EXPECT_EQ(load.unknown_frame.load(), 0);
  EXPECT_EQ(load.wrong.load(), 0);
  EXPECT_GE(discovered - kill_a, kSilence) << "the restarted A was discoverable before it could have every frame";
  EXPECT_EQ(c.server(), id_a2) << "the restarted A does not take the load after B's kill";
  EXPECT_GT(load.calls.load(), calls_at_kill_b);
}

}  // namespace
}  // namespace framegraph
