// Durable state (issue 13 §4): what only the server holds — transforms set through the service,
// pose streams created at run time — survives kill -9 of the server that acknowledged it, and a
// bad snapshot stops start-up with a clear error unless --discard-snapshot is given.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "framegraph/client/client.h"
#include "framegraph/testing/client_options.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/testing/server_process.h"

namespace framegraph {
namespace {

using client::Client;

using namespace std::chrono_literals;
using testing::Options;
using testing::ServerProcess;
using testing::TestDomain;


std::string SnapshotPath(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/fg_durability_" + std::to_string(getpid()) + "_" + name;
  std::remove(path.c_str());
  return path;
}

core::RigidTransform Tr(double x) {
  return core::RigidTransform(core::Rotation(), Eigen::Vector3d(x, 0, 0));
}

TEST(DurabilityTest, AnAcknowledgedSetAndStreamSurviveKill9) {
  const std::string snapshot = SnapshotPath("kill9");
  ServerProcess server(TestDomain(), {"--snapshot", snapshot});
  {
    Client client(Options());
    ASSERT_TRUE(client.WaitForServer(10s));
    ASSERT_TRUE(client.Set("world", "mount", core::kTimeZero, Tr(0.5), true, 5s));
    ASSERT_TRUE(client.Set("world", "base", core::FromSeconds(100), Tr(2), false, 5s));
    ASSERT_TRUE(client.CreatePoseStream("kept", "world", "mount", 0, 5s));
  }
  server.Kill();  // no clean-up: only what reached the disk before each ack counts
  server.Start();
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  core::Result<core::StampedTransform> mount = client.Lookup("world", "mount", core::kTimeZero, 5s);
  ASSERT_TRUE(mount.ok()) << mount.error().message;
  EXPECT_DOUBLE_EQ(mount->X_target_source.translation().x(), 0.5);
  core::Result<core::StampedTransform> base = client.Lookup("world", "base", core::FromSeconds(100), 5s);
  ASSERT_TRUE(base.ok()) << base.error().message;
  EXPECT_DOUBLE_EQ(base->X_target_source.translation().x(), 2);
  // The stream exists again: creating it anew is refused as a duplicate.
  const core::Status again = client.CreatePoseStream("kept", "world", "mount", 0, 5s);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("already exists"), std::string::npos) << again.error().message;
}

TEST(DurabilityTest, ACorruptSnapshotStopsStartUpUnlessDiscarded) {
  const std::string snapshot = SnapshotPath("corrupt");
  std::ofstream(snapshot) << "FGSNAP1\nnot really";
  const std::string cmd = std::string(FRAMEGRAPHD_PATH) + " --domain " + std::to_string(TestDomain()) +
                          " --no-ros2 --snapshot " + snapshot + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) output += buf;
  EXPECT_NE(pclose(pipe), 0);
  EXPECT_NE(output.find(snapshot), std::string::npos) << output;
  EXPECT_NE(output.find("truncated"), std::string::npos) << output;

  ServerProcess server(TestDomain(), {"--snapshot", snapshot, "--discard-snapshot"});
  Client client(Options());
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_TRUE(client.Set("world", "fresh", core::kTimeZero, Tr(1), true, 5s));
  EXPECT_EQ(server.Stop(), 0);
  // The next save replaced the bad file: a plain restart now loads it.
  ServerProcess again(TestDomain(), {"--snapshot", snapshot});
  Client second(Options());
  ASSERT_TRUE(second.WaitForServer(10s));
  EXPECT_TRUE(second.Lookup("world", "fresh", core::kTimeZero, 5s).ok());
}

}  // namespace
}  // namespace framegraph
