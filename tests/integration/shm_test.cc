// The frame graph in shared memory (docs/shared-memory.md) with real framegraphd processes: a
// client maps the segment read-only and answers reads from it exactly as the service does; a
// server killed with -9 leaves a segment its clients call stale; a restarted server's new
// generation is found by itself.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/client.h"
#include "framegraph/client/json_codec.h"
#include "framegraph/core/requests.h"
#include "framegraph/core/segment.h"
#include "framegraph/testing/http_get.h"
#include "framegraph/testing/metric_value.h"
#include "framegraph/testing/server_process.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/shm.h"

namespace framegraph {
namespace {

using namespace std::chrono_literals;
using client::Client;
using client::ClientOptions;
using client::Via;
using testing::TestDomain;

ClientOptions Options(Via via) {
  ClientOptions o;
  o.domain_id = TestDomain();
  o.via = via;
  o.shm_stale_after = 500ms;
  return o;
}

std::unique_ptr<testing::ServerProcess> StartServer() {
  return std::make_unique<testing::ServerProcess>(FRAMEGRAPHD_PATH, TestDomain(),
                                                  std::vector<std::string>{"--shm", "--no-ros2"});
}

core::RigidTransform Tr(double x, double y, double yaw) {
  return core::RigidTransform(*core::Rotation::FromRollPitchYaw(0, 0, yaw), Eigen::Vector3d(x, y, 0));
}

/// Waits until `client` answers reads from memory (the server beats and the segment is mapped).
bool WaitForMemory(Client& client, std::chrono::milliseconds limit = 5s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    const std::uint64_t before = client.shm_answered();
    (void)client.ListFrames(200ms);
    if (client.shm_answered() > before) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

void Populate(Client& writer) {
  for (int i = 1; i <= 5; ++i) {
    const auto t = core::FromSeconds(100 + i);
    ASSERT_TRUE(writer.Set("map", "odom", t, Tr(0.1 * i, 0, 0.01 * i), false, 2s).ok());
    ASSERT_TRUE(writer.Set("odom", "base", t, Tr(1, 0.2 * i, 0.1 * i), false, 2s).ok());
  }
  ASSERT_TRUE(writer.Set("base", "laser", core::FromSeconds(1), Tr(0.3, 0, 0), true, 2s).ok());
  ASSERT_TRUE(writer.Set("w", "island", core::FromSeconds(101), Tr(0, 0, 0), false, 2s).ok());
}

TEST(ShmTest, ReadsFromMemoryGiveTheServiceReplies) {
  auto server = StartServer();
  Client dds(Options(Via::kDds));
  ASSERT_TRUE(dds.WaitForServer(10s));
  Populate(dds);
  Client shm(Options(Via::kShm));
  ASSERT_TRUE(shm.WaitForServer(10s));
  ASSERT_TRUE(WaitForMemory(shm)) << shm.shm_why_not();
  const std::vector<std::string> lines = {
      R"({"op":"lookup","target":"map","source":"laser"})",
      R"({"op":"lookup","target":"map","source":"laser","time":102.5})",
      R"({"op":"lookup","target":"laser","source":"map","time":103.25})",
      R"({"op":"lookup","target":"map","source":"laser","time":99})",
      R"({"op":"lookup","target":"map","source":"laser","time":200})",
      R"({"op":"lookup","target":"map","source":"island"})",
      R"({"op":"lookup","target":"map","source":"nope"})",
      R"({"op":"lookup","target":"/map","source":"base"})",
      R"({"op":"lookup","target":"base","source":"odom","target_time":103,"source_time":104,"fixed":"map"})",
      R"({"op":"can_transform","target":"map","source":"laser","time":99})",
      R"({"op":"can_transform","target":"map","source":"base","time":104})",
      R"({"op":"transform_point","target":"map","source":"laser","time":102,"point":{"x":1,"y":2,"z":3}})",
      R"({"op":"transform_pose","target":"map","source":"laser","pose":{"position":{"x":1,"y":0,"z":0},"orientation":{"w":1,"x":0,"y":0,"z":0}}})",
      R"({"op":"frames"})",
      R"({"op":"convert","from":{"rpy":{"roll":0.1,"pitch":0.2,"yaw":0.3}},"to":"quaternion"})",
  };
  std::vector<core::Request> requests;
  for (const std::string& line : lines) {
    core::Result<core::Request> r = client::ParseRequestLine(line);
    ASSERT_TRUE(r.ok()) << line << ": " << r.error().message;
    requests.push_back(*r);
  }
  const std::uint64_t before = shm.shm_answered();
  for (std::size_t i = 0; i < requests.size(); ++i) {
    EXPECT_EQ(client::FormatReply(shm.Execute(requests[i], 2s)), client::FormatReply(dds.Execute(requests[i], 2s)))
        << lines[i];
  }
  // A batch of reads is one call answered from memory, in order.
  const std::vector<core::Reply> from_memory = shm.Batch(requests, 2s);
  const std::vector<core::Reply> from_service = dds.Batch(requests, 2s);
  ASSERT_EQ(from_memory.size(), from_service.size());
  for (std::size_t i = 0; i < from_memory.size(); ++i) {
    EXPECT_EQ(client::FormatReply(from_memory[i]), client::FormatReply(from_service[i])) << lines[i];
  }
  EXPECT_EQ(shm.shm_answered(), before + requests.size() + 1);
  EXPECT_EQ(dds.shm_answered(), 0U);
  // Sets still go to the service, from a client in shm mode too.
  ASSERT_TRUE(shm.Set("map", "extra", core::FromSeconds(105), Tr(1, 1, 0), false, 2s).ok());
  EXPECT_TRUE(shm.Lookup("map", "extra", core::FromSeconds(105), 2s).ok());
}

TEST(ShmTest, TheMappingIsReadOnlyAndTheObjectIs0640) {
  auto server = StartServer();
  Client dds(Options(Via::kDds));
  ASSERT_TRUE(dds.WaitForServer(10s));
  const std::string name = *transport::SegmentName(TestDomain(), "default");
  core::Result<transport::ShmMapping> m = transport::ShmMapping::Open(name);
  ASSERT_TRUE(m.ok()) << m.error().message;
  ASSERT_TRUE(core::SegmentView::Open(m->data(), m->size()).ok());
  struct stat st{};
  ASSERT_EQ(stat(("/dev/shm" + name).c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640U);
  // A store into the reader's mapping faults: the child that tries dies of SIGSEGV.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    *static_cast<volatile char*>(const_cast<void*>(m->data())) = 1;
    _exit(0);  // reached only if the store did not fault
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the store into the read-only mapping did not fault";
  EXPECT_EQ(WTERMSIG(status), SIGSEGV);
}

TEST(ShmTest, AKilledServerIsStaleAndARestartedOneIsFollowed) {
  auto server = StartServer();
  Client dds(Options(Via::kDds));
  ASSERT_TRUE(dds.WaitForServer(10s));
  Populate(dds);
  Client shm(Options(Via::kShm));
  Client automatic(Options(Via::kAuto));
  ASSERT_TRUE(WaitForMemory(shm)) << shm.shm_why_not();
  ASSERT_TRUE(WaitForMemory(automatic)) << automatic.shm_why_not();
  EXPECT_EQ(shm.shm_mappings(), 1U);
  // Killed mid-run (its ingest writing): the segment stays, its heartbeat stops.
  server->Kill();
  const auto killed = std::chrono::steady_clock::now();
  core::Status s = core::Ok{};
  while (std::chrono::steady_clock::now() - killed < 3s) {
    s = core::Status(shm.Lookup("map", "laser", core::kTimeZero, 200ms).ok() ? core::Status(core::Ok{})
                                                                                : core::InvalidArgument("stale"));
    if (!s.ok()) break;
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_FALSE(s.ok()) << "a dead server's segment was still used 3 s after the kill";
  EXPECT_LT(std::chrono::steady_clock::now() - killed, 1500ms);  // stale_after 500 ms, plus slack
  EXPECT_NE(shm.shm_why_not().find("not live"), std::string::npos) << shm.shm_why_not();
  // auto falls back to DDS, where nobody answers now: a timeout, not an answer from a dead server.
  const auto r = automatic.Lookup("map", "laser", core::kTimeZero, 300ms);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, core::ErrorCode::kTimeout);

  // A new server: a new generation under the same name, found without being told.
  server = StartServer();
  ASSERT_TRUE(dds.WaitForServer(10s));
  Populate(dds);
  const auto end = std::chrono::steady_clock::now() + 5s;
  bool ok = false;
  while (!ok && std::chrono::steady_clock::now() < end) {
    ok = shm.Lookup("map", "laser", core::FromSeconds(103), 200ms).ok();
    if (!ok) std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(ok) << shm.shm_why_not();
  EXPECT_EQ(shm.shm_mappings(), 2U);
}

TEST(ShmTest, AFullSegmentsRefusalsAndTruncationsAreInMetrics) {
  const int port = testing::FreeLoopbackPort();
  ASSERT_GT(port, 0);
  // 4 frame slots (map, odom, base and one more), 4 samples a ring.
  const std::string config = ::testing::TempDir() + "/fg_shm_metrics_" + std::to_string(getpid()) + ".json";
  std::ofstream(config) << R"({"sharedMemory": {"enabled": true, "instance": "metrics", "maxFrames": 4, "history": 4},)"
                        << R"( "http": {"listen": "127.0.0.1:)" << port << R"("}})";
  testing::ServerProcess server(FRAMEGRAPHD_PATH, TestDomain(), {"--no-ros2", "--config", config});
  ASSERT_EQ(testing::HttpGetUntil(port, "/readyz", 200, 10s).status, 200);
  const auto metric = [&](const char* name) { return testing::MetricValue(testing::HttpGet(port, "/metrics").body, name); };
  EXPECT_GT(metric("framegraph_shm_segment_bytes"), 0);
  EXPECT_EQ(metric("framegraph_shm_frames_refused_total"), 0);
  EXPECT_EQ(metric("framegraph_shm_history_truncated_total"), 0);

  ClientOptions o = Options(Via::kDds);
  Client writer(o);
  ASSERT_TRUE(writer.WaitForServer(10s));
  for (int i = 1; i <= 6; ++i) {  // 6 samples in a 4-sample ring, within the cache time: 2 dropped
    ASSERT_TRUE(writer.Set("map", "odom", core::FromSeconds(100 + i), Tr(0.1 * i, 0, 0), false, 2s).ok());
  }
  ASSERT_TRUE(writer.Set("odom", "base", core::FromSeconds(101), Tr(1, 0, 0), false, 2s).ok());
  ASSERT_TRUE(writer.Set("base", "laser", core::FromSeconds(101), Tr(1, 0, 0), false, 2s).ok());   // the 4th slot
  ASSERT_TRUE(writer.Set("laser", "cam", core::FromSeconds(101), Tr(1, 0, 0), false, 2s).ok());    // no slot
  ASSERT_TRUE(writer.Set("laser", "cam2", core::FromSeconds(101), Tr(1, 0, 0), false, 2s).ok());   // no slot
  // The graph has every frame: the service answers what the segment could not hold.
  EXPECT_TRUE(writer.Lookup("map", "cam2", core::FromSeconds(101), 2s).ok());
  EXPECT_EQ(metric("framegraph_shm_frames_refused_total"), 2);
  EXPECT_EQ(metric("framegraph_shm_history_truncated_total"), 2);
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace framegraph
