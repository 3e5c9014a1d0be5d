// Replicas under faults (issue 13 §2): kill -9 and SIGSTOP of the replica a client talks to, in
// the middle of its calls. The caller must see normal replies only (the client re-sends to the
// other replica within the call's own timeout). Each test is bounded (ctest TIMEOUT 60), uses its
// own claimed domain, loopback only, and stops every process it started.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "framegraph/testing/replicas.h"
#include "framegraph/testing/server_process.h"
#include "framegraph/testing/test_domain.h"

namespace framegraph {
namespace {

using client::Client;
using testing::ServerProcess;
using testing::TestDomain;
using namespace std::chrono_literals;

using testing::Options;
using testing::Tr;

/// Two replicas with a static world → base (x = 1.5) from a TRANSIENT_LOCAL publisher, which
/// both ingest; `clients` pinned to replica 1 (kill_me), replica 0 left to fail over to.
struct TwoReplicas {
  explicit TwoReplicas(int n_clients) {
    servers.push_back(std::make_unique<ServerProcess>(TestDomain()));
    servers.push_back(std::make_unique<ServerProcess>(TestDomain()));
    publisher_client = std::make_unique<Client>(Options());
    statics = std::make_unique<client::StaticBroadcaster>(*publisher_client, "fault_test");
    statics->SendTransform("world", "base", Tr(1.5));
    for (int i = 0; i < n_clients; ++i) clients.push_back(std::make_unique<Client>(Options()));
  }
  /// Every client has a server and sees the frame, through each replica; then all are pinned to
  /// servers[1]. False (with a message) if any step fails.
  ::testing::AssertionResult Ready() {
    for (auto& c : clients) {
      if (!c->WaitForServer(10s)) return ::testing::AssertionFailure() << "no server";
    }
    // Each replica has the static: pinned to one, then the other, a lookup succeeds.
    for (int round = 0; round < 2; ++round) {
      ServerProcess& stop = *servers[static_cast<std::size_t>(round)];
      if (testing::PinTo(Raw(), stop).empty()) return ::testing::AssertionFailure() << "pinning failed";
      for (auto& c : clients) {
        bool ok = false;
        for (int i = 0; i < 200 && !ok; ++i) {
          ok = c->Lookup("world", "base", core::kTimeZero, 2s).ok();
          if (!ok) std::this_thread::sleep_for(20ms);
        }
        if (!ok) return ::testing::AssertionFailure() << "replica " << (1 - round) << " lacks world->base";
      }
    }
    // Pinned to servers[1] (servers[0] was stopped during the last PinTo... which was round 1:
    // servers[1] stopped). Pin once more so the clients use servers[1].
    pinned = testing::PinTo(Raw(), *servers[0]);
    if (pinned.empty()) return ::testing::AssertionFailure() << "final pinning failed";
    for (auto& c : clients) {
      if (c->server() != pinned) return ::testing::AssertionFailure() << "client not pinned";
    }
    return ::testing::AssertionSuccess();
  }
  std::vector<Client*> Raw() {
    std::vector<Client*> out;
    for (auto& c : clients) out.push_back(c.get());
    return out;
  }
  std::uint64_t Failovers() {
    std::uint64_t n = 0;
    for (auto& c : clients) n += c->failovers();
    return n;
  }

  std::vector<std::unique_ptr<ServerProcess>> servers;
  std::unique_ptr<Client> publisher_client;
  std::unique_ptr<client::StaticBroadcaster> statics;
  std::vector<std::unique_ptr<Client>> clients;
  std::string pinned;
};

struct LoadResult {
  long calls = 0;
  long errors = 0;
  long wrong = 0;
  std::chrono::nanoseconds longest{0};
  std::string first_error;
};

/// Each client looks world → base up back to back on its own thread for `before`, then `fault()`
/// runs, then the load goes on for `after`.
template <typename Fault>
LoadResult RunLoad(TwoReplicas& r, std::chrono::milliseconds before, Fault fault, std::chrono::milliseconds after) {
  std::atomic<bool> running{true};
  std::vector<LoadResult> per(r.clients.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < r.clients.size(); ++i) {
    threads.emplace_back([&, i] {
      Client& c = *r.clients[i];
      LoadResult& out = per[i];
      while (running.load()) {
        const auto t0 = std::chrono::steady_clock::now();
        auto got = c.Lookup("world", "base", core::kTimeZero, 2s);  // the default-sized timeout
        const auto dt = std::chrono::steady_clock::now() - t0;
        out.longest = std::max<std::chrono::nanoseconds>(out.longest, dt);
        ++out.calls;
        if (!got.ok()) {
          if (out.errors++ == 0) out.first_error = got.error().message;
        } else if (got->X_target_source.translation().x() != 1.5) {
          ++out.wrong;
        }
      }
    });
  }
  std::this_thread::sleep_for(before);
  fault();
  std::this_thread::sleep_for(after);
  running.store(false);
  for (auto& t : threads) t.join();
  LoadResult total;
  for (const auto& p : per) {
    total.calls += p.calls;
    total.errors += p.errors;
    total.wrong += p.wrong;
    total.longest = std::max(total.longest, p.longest);
    if (total.first_error.empty()) total.first_error = p.first_error;
  }
  return total;
}

/// Load clients per test: 4, or FRAMEGRAPH_FAULT_CLIENTS (the figure in docs uses 16).
int LoadClients() {
  const char* v = std::getenv("FRAMEGRAPH_FAULT_CLIENTS");
  const int n = v != nullptr ? std::atoi(v) : 0;
  return n > 0 && n <= 64 ? n : 4;
}

TEST(ReplicaFaultTest, Kill9OfTheAnsweringReplicaUnderLoadGivesNoErrors) {
  TwoReplicas r(LoadClients());
  ASSERT_TRUE(r.Ready());
  const std::uint64_t failovers_before = r.Failovers();
  // The CPU each replica spends under the load before the kill: only the answering one's rises
  // (printed for the figure; not asserted, the machine is shared).
  double cpu0 = 0, cpu1 = 0;
  const LoadResult load = RunLoad(
      r, 1000ms,
      [&] {
        cpu0 = testing::CpuSeconds(r.servers[0]->pid());
        cpu1 = testing::CpuSeconds(r.servers[1]->pid());
        r.servers[1]->Kill();
      },
      1500ms);
  std::printf("CPU seconds of each replica by the kill (started with the load): idle %.2f, answering %.2f\n", cpu0,
              cpu1);
  std::printf("kill -9 under load: %ld calls, %ld errors, %ld wrong, longest call %.1f ms, %llu failovers\n",
              load.calls, load.errors, load.wrong, std::chrono::duration<double, std::milli>(load.longest).count(),
              static_cast<unsigned long long>(r.Failovers() - failovers_before));
  EXPECT_EQ(load.errors, 0) << load.first_error;
  EXPECT_EQ(load.wrong, 0);
  EXPECT_GT(r.Failovers(), failovers_before);  // the mechanism did the work, not luck
  for (auto& c : r.clients) EXPECT_NE(c->server(), r.pinned);  // moved to the survivor
}

TEST(ReplicaFaultTest, SigstopOfTheAnsweringReplicaUnderLoadGivesNoErrors) {
  TwoReplicas r(LoadClients());
  ASSERT_TRUE(r.Ready());
  const std::uint64_t failovers_before = r.Failovers();
  const LoadResult load = RunLoad(r, 500ms, [&] { testing::StopProcess(r.servers[1]->pid()); }, 1500ms);
  kill(r.servers[1]->pid(), SIGCONT);
  std::printf("SIGSTOP under load: %ld calls, %ld errors, %ld wrong, longest call %.1f ms, %llu failovers\n",
              load.calls, load.errors, load.wrong, std::chrono::duration<double, std::milli>(load.longest).count(),
              static_cast<unsigned long long>(r.Failovers() - failovers_before));
  EXPECT_EQ(load.errors, 0) << load.first_error;
  EXPECT_EQ(load.wrong, 0);
  EXPECT_GT(r.Failovers(), failovers_before);
}

// Each idempotent op kind, alone, fails over: pinned to replica 1, which is then stopped.
TEST(ReplicaFaultTest, EveryIdempotentOpKindFailsOver) {
  TwoReplicas r(1);
  ASSERT_TRUE(r.Ready());
  Client& c = *r.clients[0];
  using Check = std::function<::testing::AssertionResult()>;
  const auto ok = [](bool b, const std::string& what) {
    return b ? ::testing::AssertionSuccess() : ::testing::AssertionFailure() << what;
  };
  const std::vector<std::pair<std::string, Check>> ops = {
      {"lookup", [&] { auto x = c.Lookup("world", "base", core::kTimeZero, 2s); return ok(x.ok(), x.ok() ? "" : x.error().message); }},
      {"can_transform", [&] { auto x = c.CanTransform("world", "base", core::kTimeZero, 2s); return ok(x.ok() && x->possible(), "can_transform"); }},
      {"transform_point", [&] { auto x = c.TransformPoint("world", "base", core::kTimeZero, Eigen::Vector3d(1, 0, 0), 2s); return ok(x.ok() && (*x).x() == 2.5, "transform_point"); }},
      {"frames", [&] { auto x = c.ListFrames(2s); return ok(x.ok() && !x->empty(), x.ok() ? std::to_string(x->size()) + " frames" : x.error().message); }},
      {"graph", [&] { auto x = c.Graph(2s); return ok(x.ok() && x->find("base") != std::string::npos, "graph"); }},
      {"batch", [&] {
         std::vector<core::Request> batch = {core::LookupRequest{core::TransformQuery{"world", "base", core::kTimeZero, std::nullopt}},
                                             core::FramesRequest{}};
         auto x = c.Batch(batch, 2s);
         return ok(x.size() == 2 && !core::IsError(x[0]) && !core::IsError(x[1]), "batch");
       }},
  };
  for (const auto& [name, check] : ops) {
    // Re-pin to replica 1 (replica 0 stopped for one call), then stop replica 1 for this op.
    ASSERT_FALSE(testing::PinTo({&c}, *r.servers[0]).empty()) << name;
    ASSERT_EQ(c.server(), r.pinned) << name;
    const std::uint64_t before = c.failovers();
    testing::StopProcess(r.servers[1]->pid());
    const auto t0 = std::chrono::steady_clock::now();
    const ::testing::AssertionResult result = check();
    const auto dt = std::chrono::steady_clock::now() - t0;
    kill(r.servers[1]->pid(), SIGCONT);
    EXPECT_TRUE(result) << name;
    EXPECT_GT(c.failovers(), before) << name;
    EXPECT_NE(c.server(), r.pinned) << name;
    std::printf("%s failed over in %.1f ms\n", name.c_str(), std::chrono::duration<double, std::milli>(dt).count());
  }
}

// A wait in flight on a replica that dies is moved, with its remaining timeout, to the other.
TEST(ReplicaFaultTest, WaitForTransformSurvivesKill9OfItsReplica) {
  TwoReplicas r(1);
  ASSERT_TRUE(r.Ready());
  Client& c = *r.clients[0];
  const auto t0 = std::chrono::steady_clock::now();
  auto waiting = c.WaitForTransformAsync("world", "late", core::kTimeZero, 8s);
  std::this_thread::sleep_for(300ms);  // the wait is registered on replica 1
  r.servers[1]->Kill();
  std::this_thread::sleep_for(500ms);  // replica 0 has the wait now (health ping, re-send)
  r.statics->SendTransform("world", "late", Tr(4));
  auto got = waiting.get();  // bounded by the call's own timeout (a deferred future: get() waits)
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got->X_target_source.translation().x(), 4);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 8s);
  EXPECT_GE(c.failovers(), 1u);
}

}  // namespace
}  // namespace framegraph
