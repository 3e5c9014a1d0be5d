// Pose streams without DDS: what reaches the sink, and when. The server itself holds a stream's
// samples back until its replica has caught up (PoseStreams' `publishing` flag).
#include "framegraph/server/pose_streams.h"

#include <functional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/core/frame_graph.h"

namespace framegraph::server {
namespace {

struct RecordingSink : PoseSink {
  void Publish(const core::PoseStreamSample& sample) override { samples.push_back(sample); }
  void End(const std::string& stream) override { ended.push_back(stream); }
  std::vector<core::PoseStreamSample> samples;
  std::vector<std::string> ended;
};

/// Timers run by the test: RunDue() runs what is queued (a tick schedules the next one).
struct ManualTimers : Timers {
  void At(Clock::time_point, std::function<void()> fn) override { queued.push_back(std::move(fn)); }
  void RunDue() {
    std::vector<std::function<void()>> now;
    now.swap(queued);
    for (auto& fn : now) fn();
  }
  std::vector<std::function<void()>> queued;
};

struct PoseStreamsTest : ::testing::Test {
  void SetUp() override {
    ASSERT_TRUE(graph.Set("map", "base", core::FromSeconds(1.0), core::RigidTransform(), false, "test"));
  }
  core::FrameGraph graph;
  RecordingSink sink;
  ManualTimers timers;
};

TEST_F(PoseStreamsTest, APublishingStreamSendsEachNewStampOnce) {
  PoseStreams streams(graph, sink, timers, 8);
  ASSERT_TRUE(streams.Create(core::CreateStreamOp{"ticked", "map", "base", 10.0}));
  timers.RunDue();
  timers.RunDue();  // the same stamp again: nothing new to say
  ASSERT_EQ(sink.samples.size(), 1u);
  EXPECT_EQ(sink.samples[0].stream, "ticked");
  EXPECT_EQ(sink.samples[0].seq, PoseStreams::SeqOf(core::FromSeconds(1.0)));
  ASSERT_TRUE(graph.Set("map", "base", core::FromSeconds(2.0), core::RigidTransform(), false, "test"));
  timers.RunDue();
  EXPECT_EQ(sink.samples.size(), 2u);
}

TEST_F(PoseStreamsTest, NothingIsPublishedOrCountedUntilStartPublishing) {
  PoseStreams streams(graph, sink, timers, 8, /*publishing=*/false);
  EXPECT_FALSE(streams.publishing());
  ASSERT_TRUE(streams.Create(core::CreateStreamOp{"ticked", "map", "base", 10.0}));
  ASSERT_TRUE(streams.Create(core::CreateStreamOp{"on_change", "map", "base", 0.0}));
  ASSERT_TRUE(streams.Create(core::CreateStreamOp{"broken", "map", "nowhere", 0.0}));
  timers.RunDue();
  streams.GraphChanged();
  EXPECT_TRUE(sink.samples.empty());
  EXPECT_EQ(streams.published(), 0u);
  EXPECT_EQ(streams.failures(), 0u);  // an evaluation held back is not an outage

  streams.StartPublishing();  // on-change streams at once, with the stamp they hold back
  ASSERT_EQ(sink.samples.size(), 1u);
  EXPECT_EQ(sink.samples[0].stream, "on_change");
  EXPECT_EQ(streams.failures(), 1u);
  timers.RunDue();  // rate streams at their next tick
  ASSERT_EQ(sink.samples.size(), 2u);
  EXPECT_EQ(sink.samples[1].stream, "ticked");
  EXPECT_EQ(sink.samples[1].stamp, core::FromSeconds(1.0));
  streams.StartPublishing();  // idempotent
  EXPECT_EQ(sink.samples.size(), 2u);
}

}  // namespace
}  // namespace framegraph::server
