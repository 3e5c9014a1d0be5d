// Issue 13: a pose stream keeps flowing after the replica that served it dies. Every replica runs
// every stream (definitions replicated on framegraph/pose_streams) and publishes it with its own
// OWNERSHIP EXCLUSIVE strength; the subscriber takes the strongest live writer and drops samples
// whose seq is not newer. kill -9 of the owner: the subscriber sees a gap (printed, not asserted)
// and no duplicate or backward sample. Bounded (ctest TIMEOUT 60), own domain, loopback only.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "framegraph/client/pose_subscription.h"
#include "framegraph/testing/replicas.h"
#include "framegraph/testing/server_process.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/topics.h"

namespace framegraph {
namespace {

using client::Client;
using testing::ServerProcess;
using testing::TestDomain;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct Arrival {
  std::uint64_t seq;
  core::TimePoint stamp;
  Clock::time_point at;
};

TEST(PoseStreamFaultTest, AStreamContinuesFromTheSurvivorWhenItsReplicaIsKilled) {
  ServerProcess s0(TestDomain(), {"--no-ros2"}), s1(TestDomain(), {"--no-ros2"});
  Client c(testing::Options());
  ASSERT_TRUE(c.WaitForServer(10s));
  // Each replica's id, and so its pose writer's strength: the owner of the stream is the stronger.
  const std::string id1 = testing::PinTo({&c}, s0);
  auto stats1 = c.Stats(5s);
  const std::string id0 = testing::PinTo({&c}, s1);
  auto stats0 = c.Stats(5s);
  ASSERT_FALSE(id0.empty());
  ASSERT_FALSE(id1.empty());
  ASSERT_TRUE(stats0.ok() && stats1.ok());
  const bool owner_is_0 =
      transport::PoseWriterStrength(stats0->server_id) > transport::PoseWriterStrength(stats1->server_id);
  ServerProcess& owner = owner_is_0 ? s0 : s1;

  // A moving base at 100 Hz; the stream, created through whichever replica c talks to, at 50 Hz.
  Client publisher_client(testing::Options());
  client::Broadcaster tf(publisher_client, "pose_stream_fault_test");
  int published = 0;
  testing::Repeating publisher(10ms, [&] {
    tf.SendTransform("world", "base", std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now()),
                     testing::Tr(++published));
  });

  std::mutex mutex;
  std::vector<Arrival> arrivals;
  auto sub = c.SubscribePose("follow", [&](const client::PoseUpdate& u) {
    std::lock_guard lock(mutex);
    arrivals.push_back({u.seq, u.stamp, Clock::now()});
  });
  // The create goes to one replica; the acknowledgement waited for the other's.
  bool created = false;
  for (int i = 0; i < 100 && !created; ++i) {
    created = c.CreatePoseStream("follow", "world", "base", 50, 5s).ok();
    if (!created) std::this_thread::sleep_for(50ms);  // world -> base not there yet is fine: retry
  }
  ASSERT_TRUE(created);
  std::this_thread::sleep_for(1500ms);
  std::size_t before_kill;
  {
    std::lock_guard lock(mutex);
    before_kill = arrivals.size();
  }
  ASSERT_GT(before_kill, 10u) << "the stream does not flow";
  // Every replica runs the stream (asked of each with the other stopped for the call).
  ServerProcess& survivor = owner_is_0 ? s1 : s0;
  ASSERT_FALSE(testing::PinTo({&c}, owner).empty());
  auto survivor_stats = c.Stats(5s);
  ASSERT_TRUE(survivor_stats.ok());
  EXPECT_EQ(survivor_stats->pose_streams, 1u) << "the stream's definition did not reach the other replica";
  ASSERT_FALSE(testing::PinTo({&c}, survivor).empty());
  auto owner_stats = c.Stats(5s);
  ASSERT_TRUE(owner_stats.ok());
  EXPECT_EQ(owner_stats->pose_streams, 1u);
  const auto kill_at = Clock::now();
  owner.Kill();
  std::this_thread::sleep_for(2000ms);
  publisher.Stop();
  const std::uint64_t dropped = sub->dropped();
  sub.reset();  // no callback runs after this

  std::size_t after_kill = 0, backward = 0;
  Clock::duration longest_gap{0}, gap_at_kill{0};
  for (std::size_t i = 1; i < arrivals.size(); ++i) {
    if (arrivals[i].seq <= arrivals[i - 1].seq || arrivals[i].stamp <= arrivals[i - 1].stamp) ++backward;
    const auto gap = arrivals[i].at - arrivals[i - 1].at;
    longest_gap = std::max(longest_gap, gap);
    if (arrivals[i - 1].at <= kill_at && arrivals[i].at > kill_at) gap_at_kill = gap;
    if (arrivals[i].at > kill_at) ++after_kill;
  }
  std::printf("pose stream at 50 Hz, owner (replica %d) killed: %zu samples before, %zu after; gap across the kill "
              "%.1f ms, longest gap %.1f ms; %zu duplicate or older samples dropped by the subscriber; %zu out of "
              "order delivered\n",
              owner_is_0 ? 0 : 1, before_kill, after_kill,
              std::chrono::duration<double, std::milli>(gap_at_kill).count(),
              std::chrono::duration<double, std::milli>(longest_gap).count(),
              static_cast<std::size_t>(dropped), backward);
  EXPECT_EQ(backward, 0u) << "a duplicate or backward sample reached the callback";
  EXPECT_GT(after_kill, 20u) << "the stream did not continue from the survivor";
}

}  // namespace
}  // namespace framegraph
