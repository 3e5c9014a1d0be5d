// Hostile and unlucky peers against a real framegraphd (issue 11's defects 1, 2 and 6): clients
// that flood and vanish, made-up client ids, waits left behind, replies and batches above the caps.
// Each test runs on its own claimed domain; framegraph-abuse-client plays the peer as a process.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/client.h"
#include "framegraph/testing/client_options.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/testing/server_process.h"

extern char** environ;

namespace framegraph {
namespace {

using client::Client;

using namespace std::chrono_literals;
using testing::Options;
using testing::ServerProcess;
using testing::TestDomain;


/// Runs framegraph-abuse-client with `args` on this test's domain; returns its exit status (-1 if
/// it did not exit normally) and its stdout.
int RunAbuser(std::vector<std::string> args, std::string* out = nullptr) {
  std::string cmd = FRAMEGRAPH_ABUSE_CLIENT_PATH;
  for (const auto& a : args) cmd += " " + a;
  cmd += " --domain " + std::to_string(TestDomain()) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::string text;
  char buf[256];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) text += buf;
  const int status = pclose(pipe);
  if (out != nullptr) *out = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string WriteConfig(const std::string& json) {
  const std::string path = ::testing::TempDir() + "/fg_abuse_" + std::to_string(getpid()) + ".json";
  std::ofstream(path) << json;
  return path;
}

core::StatsSnapshot StatsOf(Client& client) {
  core::Result<core::StatsSnapshot> s = client.Stats(5s);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? *s : core::StatsSnapshot{};
}

// Defect 1: a client that flooded single-op requests and exited with requests queued made the
// server delete its reply writer from inside a listener; within 7-14 rounds the server deadlocked
// and ignored SIGTERM. Writers are now created and deleted only on the channel's owner thread.
TEST(AbuseTest, ClientsThatFloodAndVanishNeverWedgeTheServer) {
  ServerProcess server(TestDomain());
  for (int round = 0; round < 12; ++round) {
    ASSERT_EQ(RunAbuser({"flood", "--ms", "300", "--depth", "64"}), 0) << "round " << round;
    Client client(Options());
    ASSERT_TRUE(client.WaitForServer(10s)) << "no answer after round " << round;
  }
  EXPECT_EQ(server.Stop(), 0) << "framegraphd did not stop cleanly on SIGTERM";
}

// Defect 2: made-up client ids each got a reply writer, never deleted; at ~16,400 Cyclone refused
// every new client. Now an id is served only when its reader exists.
TEST(AbuseTest, MadeUpClientIdsCostNoState) {
  ServerProcess server(TestDomain());
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_EQ(RunAbuser({"madeup", "--count", "2000"}), 0);
  core::StatsSnapshot s;
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  do {
    s = StatsOf(client);
    if (s.refused_requests >= 1990) break;
    std::this_thread::sleep_for(100ms);
  } while (std::chrono::steady_clock::now() < deadline);
  // A writer's first samples can be lost before the server's reader has matched it (recovered by
  // the next heartbeat, ~100 ms later): all but a few of the 2000 reach the server.
  EXPECT_GE(s.refused_requests, 1990u);
  EXPECT_EQ(s.clients, 1u) << "only the asking client itself has reply state";
  Client fresh(Options());
  EXPECT_TRUE(fresh.WaitForServer(10s));
}

// Defect 6: 100,000 waits with huge timeouts added 73 MB and outlived their client.
TEST(AbuseTest, WaitsAreCappedAndDieWithTheirClient) {
  ServerProcess server(TestDomain());
  std::string out;
  ASSERT_EQ(RunAbuser({"waits", "--count", "1100"}, &out), 0) << out;
  // 1024 per client by default: the rest were refused at once. The abuser sends raw, ignoring the
  // contract's window of 64 requests unanswered per replica, so under load a few of its requests
  // (KEEP_LAST kRequestHistory) or of the refusals to it (KEEP_LAST kReplyHistory per client) can
  // be overwritten before they are delivered: two suites side by side saw 75. Without the cap none
  // is refused. The exact cap is DispatcherTest.WaitsAreCappedPerClientAndInTotalAndTheirTimeoutIsBounded's.
  int refused = -1;
  int sent = -1;
  ASSERT_EQ(std::sscanf(out.c_str(), "refused %d of %d", &refused, &sent), 2) << out;
  EXPECT_EQ(sent, 1100) << out;
  EXPECT_GE(refused, 50) << out;
  EXPECT_LE(refused, 76) << out;
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  core::StatsSnapshot s;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  do {
    s = StatsOf(client);
    if (s.pending_waits == 0) break;
    std::this_thread::sleep_for(200ms);
  } while (std::chrono::steady_clock::now() < deadline);
  EXPECT_EQ(s.pending_waits, 0u) << "the waits of a client that has gone are still pending";
}

// Defect 6: one `frames` reply was 100 MB. A reply above maxReplyBytes becomes an error that says
// so, in place; and a batch above maxQueuedOpsPerClient is refused as "server busy".
TEST(AbuseTest, RepliesAndQueuedWorkAboveTheCapsAreRefusedInPlace) {
  const std::string config = WriteConfig(R"({"limits": {"maxReplyBytes": 4096, "maxQueuedOpsPerClient": 100}})");
  ServerProcess server(TestDomain(), {"--config", config});
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  const core::RigidTransform X;
  for (int i = 0; i < 60; ++i) {
    ASSERT_TRUE(client.Set("world", "frame_with_a_longish_name_" + std::to_string(i), core::FromSeconds(1), X, true, 5s));
  }
  core::Result<std::vector<core::FrameInfo>> frames = client.ListFrames(5s);
  ASSERT_FALSE(frames.ok());
  EXPECT_EQ(frames.error().code, core::ErrorCode::kInvalidArgument);
  EXPECT_NE(frames.error().message.find("maxReplyBytes"), std::string::npos) << frames.error().message;
  EXPECT_TRUE(client.Lookup("world", "frame_with_a_longish_name_7", core::kTimeZero, 5s).ok());

  std::vector<core::Request> big(200, core::Request(core::LookupRequest{core::TransformQuery{
                                          "world", "frame_with_a_longish_name_7", core::kTimeZero, std::nullopt}}));
  const std::vector<core::Reply> replies = client.Batch(big, 5s);
  ASSERT_EQ(replies.size(), big.size());
  for (const core::Reply& r : replies) {
    ASSERT_TRUE(core::IsError(r));
    EXPECT_NE(std::get<core::Error>(r).message.find("maxQueuedOpsPerClient"), std::string::npos)
        << std::get<core::Error>(r).message;
  }
  std::vector<core::Request> small(30, big.front());  // 30 results fit in 4096 bytes
  for (const core::Reply& r : client.Batch(small, 5s)) EXPECT_FALSE(core::IsError(r));
}

}  // namespace
}  // namespace framegraph
