// The snapshot file: round trip, and each way a file can be bad gives an error naming the file,
// never half a graph; the durable state's group commit.
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/core/str_cat.h"
#include "framegraph/server/snapshot.h"

namespace framegraph::server {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/fg_snapshot_" + std::to_string(getpid()) + "_" + name;
}

std::shared_ptr<spdlog::logger> Log() { return std::make_shared<spdlog::logger>("test"); }

core::SetRequest Set(std::string child, bool is_static) {
  core::SetRequest s;
  s.parent = "world";
  s.child = std::move(child);
  s.stamp = core::FromSeconds(12.5);
  s.is_static = is_static;
  s.p_PoCo_P = {1, 2, 3};
  s.q_PC = {0, 0, 0, 1};
  s.authority = "framegraph-service";
  return s;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::string LoadError(const std::string& path) {
  try {
    LoadSnapshot(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(SnapshotTest, RoundTripsTransformsAndStreams) {
  const std::string path = TempPath("round_trip");
  DurableState state(path, "server-a", Log());
  state.RecordSet(Set("base", true));
  state.RecordSet(Set("arm", false));
  state.RecordSet(Set("base", true));  // the latest per child, once
  state.RecordStreamCreated(core::CreateStreamOp{"s", "world", "arm", 5});
  state.RecordStreamCreated(core::CreateStreamOp{"gone", "world", "arm", 0});
  state.RecordStreamDeleted("gone");
  ASSERT_TRUE(state.Flush().ok());
  const std::optional<snapshot::Snapshot> s = LoadSnapshot(path);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->server_id(), "server-a");
  const std::vector<core::SetRequest> sets = TransformsOf(*s);
  ASSERT_EQ(sets.size(), 2u);
  EXPECT_EQ(sets[0].child, "arm");
  EXPECT_FALSE(sets[0].is_static);
  EXPECT_EQ(sets[1].child, "base");
  EXPECT_TRUE(sets[1].is_static);
  EXPECT_EQ(sets[1].stamp, core::FromSeconds(12.5));
  EXPECT_EQ(sets[1].p_PoCo_P, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(sets[1].q_PC, (core::QuaternionWxyz{0, 0, 0, 1}));
  EXPECT_EQ(sets[1].authority, "framegraph-service");
  const std::vector<core::CreateStreamOp> streams = StreamsOf(*s);
  ASSERT_EQ(streams.size(), 1u);
  EXPECT_EQ(streams[0].name, "s");
  EXPECT_EQ(streams[0].rate_hz, 5);
}

TEST(SnapshotTest, AMissingFileIsNoSnapshotAndAnEmptyPathWritesNothing) {
  EXPECT_FALSE(LoadSnapshot(TempPath("does_not_exist")).has_value());
  DurableState off("", "x", Log());
  EXPECT_FALSE(off.durable());
  off.RecordSet(Set("a", true));
  EXPECT_TRUE(off.Flush().ok());
}

TEST(SnapshotTest, EveryKindOfBadFileIsAnErrorNamingTheFile) {
  const std::string path = TempPath("bad");
  DurableState state(path, "server-a", Log());
  state.RecordSet(Set("base", true));
  ASSERT_TRUE(state.Flush().ok());
  const std::string good = ReadAll(path);

  std::ofstream(path, std::ios::binary) << good.substr(0, good.size() - 3);
  std::string e = LoadError(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("--discard-snapshot"), std::string::npos) << e;

  std::string flipped = good;
  flipped[flipped.size() - 2] = static_cast<char>(flipped[flipped.size() - 2] ^ 0x5a);
  std::ofstream(path, std::ios::binary) << flipped;
  EXPECT_NE(LoadError(path).find("CRC-32 mismatch"), std::string::npos) << LoadError(path);

  std::ofstream(path, std::ios::binary) << "{\"not\": \"a snapshot\"}";
  EXPECT_NE(LoadError(path).find("wrong magic"), std::string::npos) << LoadError(path);

  std::ofstream(path, std::ios::binary) << "FGS";
  EXPECT_NE(LoadError(path).find("truncated"), std::string::npos) << LoadError(path);
}

TEST(SnapshotTest, ConcurrentFlushesLoseNothing) {
  const std::string path = TempPath("group_commit");
  DurableState state(path, "server-a", Log());
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&state, t] {
      for (int i = 0; i < 25; ++i) {
        state.RecordSet(Set(framegraph::core::StrCat("f", std::to_string(t), "_", std::to_string(i)), true));
        ASSERT_TRUE(state.Flush().ok());
      }
    });
  }
  for (auto& th : threads) th.join();
  const std::optional<snapshot::Snapshot> s = LoadSnapshot(path);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->transforms_size(), 100);
}

TEST(SnapshotTest, AFailedWriteIsReportedNotSwallowed) {
  DurableState state("/nonexistent-dir/fg.snapshot", "server-a", Log());
  state.RecordSet(Set("base", true));
  const core::Status s = state.Flush();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("/nonexistent-dir/fg.snapshot.tmp"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace framegraph::server
