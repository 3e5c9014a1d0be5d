#include "framegraph/recording/recording_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/recording/mcap_reader.h"
#include "recording_fixtures.h"

namespace framegraph::recording {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::AddTfChannels;
using testing::BuildFile;
using testing::kSecond;
using testing::TfPayload;

// Frames: M map, O odom, B base_link, L laser, C camera.
std::vector<std::uint8_t> Robot(std::uint64_t seconds, std::size_t chunk_size = 400) {
  McapWriterOptions options;
  options.chunk_size = chunk_size;
  return BuildFile(
      [&](McapWriter& w) {
        const testing::TfChannels c = AddTfChannels(w);
        const std::uint16_t other = w.AddChannel(0, "/chatter", "json", {});
        ASSERT_TRUE(w.WriteLatched(c.tf_static, 1, 1, 100 * kSecond, 100 * kSecond,
                                   TfPayload("base_link", "laser", 0, 0.25))
                        .ok());
        WireTransformBatch cam;
        cam.authority = "mounts";
        cam.transforms.push_back({{0, 0}, "base_link", "camera", 0, 0, 0.5, 1, 0, 0, 0});
        ASSERT_TRUE(w.WriteLatched(c.fg_tf_static, 2, 1, 100 * kSecond, 100 * kSecond, EncodeWireTransformBatch(cam)).ok());
        for (std::uint32_t i = 0; i <= seconds * 10; ++i) {
          const std::uint64_t t = 100 * kSecond + i * (kSecond / 10);
          const auto sec = static_cast<std::int32_t>(t / kSecond);
          const auto nsec = static_cast<std::uint32_t>(t % kSecond);
          // odom->base_link moves 1 m/s along x; map->odom comes on framegraph/tf at 1 Hz.
          ASSERT_TRUE(w.Write(c.tf, i + 1, t, t, TfPayload("odom", "base_link", sec, 0.1 * i, nsec)).ok());
          if (i % 10 == 0) {
            WireTransformBatch b;
            b.authority = "localizer";
            b.transforms.push_back({{sec, nsec}, "map", "odom", 10, 0, 0, 1, 0, 0, 0});
            ASSERT_TRUE(w.Write(c.fg_tf, i / 10 + 1, t, t, EncodeWireTransformBatch(b)).ok());
            const std::vector<std::uint8_t> j = {'{', '}'};
            ASSERT_TRUE(w.Write(other, i, t, t, j).ok());
          }
        }
      },
      options);
}

core::Result<LoadedRecording> Load(const std::vector<std::uint8_t>& bytes, LoadOptions options = {}) {
  return LoadRecording(bytes, options);
}

TEST(RecordingLoaderTest, FillsTheGraphFromEveryTransformTopic) {
  const std::vector<std::uint8_t> bytes = Robot(30);
  core::Result<LoadedRecording> loaded = Load(bytes);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  const LoadReport& r = loaded->report;
  EXPECT_EQ(r.messages, 2u + 301u + 31u);
  EXPECT_GT(r.latched_repeats, 0u) << "the statics were repeated in later chunks and skipped";
  EXPECT_EQ(r.transforms, r.messages);
  EXPECT_EQ(r.rejected, 0u);
  EXPECT_EQ(r.other_messages, 31u);
  EXPECT_EQ(r.other_topics, std::vector<std::string>{"/chatter"});
  EXPECT_EQ(core::ToNanoseconds(r.first_stamp), 100 * static_cast<std::int64_t>(kSecond));
  EXPECT_EQ(core::ToNanoseconds(r.last_stamp), 130 * static_cast<std::int64_t>(kSecond));
  EXPECT_EQ(r.cache_time, std::chrono::seconds(31));
  EXPECT_EQ(r.first_log_time, 100 * kSecond);
  EXPECT_EQ(r.last_log_time, 130 * kSecond);

  // The whole recording is in the graph: the first second can still be looked up.
  const core::FrameGraph& graph = *loaded->graph;
  core::Result<core::StampedTransform> X_ML = graph.Lookup("map", "laser", core::FromSeconds(100.55));
  ASSERT_TRUE(X_ML.ok()) << X_ML.error().message;
  EXPECT_NEAR(X_ML->X_target_source.translation().x(), 10 + 0.55 + 0.25, 1e-9);
  core::Result<core::StampedTransform> X_MC = graph.LookupLatest("map", "camera");
  ASSERT_TRUE(X_MC.ok()) << X_MC.error().message;
  EXPECT_EQ(X_MC->stamp, core::FromSeconds(130));
  EXPECT_NEAR(X_MC->X_target_source.translation().x(), 10 + 30, 1e-9);
  EXPECT_NEAR(X_MC->X_target_source.translation().z(), 0.5, 1e-12);
  bool saw_authority = false;
  for (const core::FrameInfo& f : graph.Frames()) {
    if (f.name == "laser") {
      EXPECT_TRUE(f.is_static);
    }
    if (f.name == "odom") saw_authority = f.authority == "localizer";
  }
  EXPECT_TRUE(saw_authority);
}

TEST(RecordingLoaderTest, CacheTimeCanBeGiven) {
  LoadOptions options;
  options.cache_time = std::chrono::seconds(2);
  core::Result<LoadedRecording> loaded = Load(Robot(30), options);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_FALSE(loaded->graph->Lookup("map", "laser", core::FromSeconds(100.55)).ok()) << "aged out of a 2 s cache";
  EXPECT_TRUE(loaded->graph->Lookup("map", "laser", core::FromSeconds(129.5)).ok());
}

TEST(RecordingLoaderTest, FramesTheGraphRefusesAreCountedNotFatal) {
  const std::vector<std::uint8_t> bytes = BuildFile([](McapWriter& w) {
    const testing::TfChannels c = AddTfChannels(w);
    ASSERT_TRUE(w.Write(c.tf, 1, 1, 1, TfPayload("map", "bad frame", 1, 0)).ok());
    ASSERT_TRUE(w.Write(c.tf, 2, 2, 2, TfPayload("map", "good", 1, 0)).ok());
  });
  core::Result<LoadedRecording> loaded = Load(bytes);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->report.transforms, 1u);
  EXPECT_EQ(loaded->report.rejected, 1u);
  ASSERT_EQ(loaded->report.rejections.size(), 1u);
  EXPECT_THAT(loaded->report.rejections[0], StartsWith("map -> bad frame: "));
}

/// The file offset of the first record ReadAll reports through `pick` (a channel or message).
std::uint64_t OffsetOfFirst(const std::vector<std::uint8_t>& bytes, bool channel, const std::string& topic) {
  core::Result<McapReader> reader = McapReader::Open(bytes);
  std::uint64_t found = 0;
  std::map<std::uint16_t, std::string> topics;
  McapReader::Visitor v;
  v.on_channel = [&](const mcap::Channel& c) {
    topics[c.id] = c.topic;
    if (channel && found == 0 && c.topic == topic) found = c.offset;
    return core::Status(core::Ok{});
  };
  v.on_message = [&](const mcap::MessageView& m) {
    if (!channel && found == 0 && topics[m.channel_id] == topic) found = m.offset;
    return core::Status(core::Ok{});
  };
  EXPECT_TRUE(reader->ReadAll(v).ok());
  return found;
}

TEST(RecordingLoaderTest, UnknownSchemaOnATfTopicNamesTheChannel) {
  const std::vector<std::uint8_t> bytes = BuildFile([](McapWriter& w) {
    const std::uint16_t s = w.AddSchema("std_msgs/msg/String", "ros2msg", "string data\n");
    const std::uint16_t c = w.AddChannel(s, "/tf", "cdr", {});
    ASSERT_TRUE(w.Write(c, 1, 1, 1, TfPayload("a", "b", 1, 0)).ok());
  });
  core::Result<LoadedRecording> loaded = Load(bytes);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.error().message,
            "unknown schema: Channel record at offset " + std::to_string(OffsetOfFirst(bytes, true, "/tf")) +
                " puts topic /tf in 'std_msgs/msg/String' (encoding 'ros2msg'), not tf2_msgs/msg/TFMessage or "
                "framegraph::wire::TransformBatch");
}

TEST(RecordingLoaderTest, GarbageCdrNamesTheMessage) {
  const std::vector<std::uint8_t> bytes = BuildFile([](McapWriter& w) {
    const testing::TfChannels c = AddTfChannels(w);
    ASSERT_TRUE(w.Write(c.tf, 1, 5, 5, TfPayload("a", "b", 1, 0)).ok());
    const std::vector<std::uint8_t> garbage = {0x00, 0x01, 0x00, 0x00, 0xFF, 0xFF, 0x00, 0x00};
    ASSERT_TRUE(w.Write(c.tf_static, 1, 7, 7, garbage).ok());
  });
  core::Result<LoadedRecording> loaded = Load(bytes);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.error().message,
            "Message record at offset " + std::to_string(OffsetOfFirst(bytes, false, "/tf_static")) +
                " on /tf_static (log time 7): cdr: sequence transforms claims 65535 elements, but only 0 bytes are "
                "left at payload offset 4");
}

TEST(RecordingLoaderTest, FileErrorsStartWithThePath) {
  core::Result<LoadedRecording> missing = LoadRecordingFile("/nonexistent/x.mcap");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.error().message, HasSubstr("/nonexistent/x.mcap"));
}

}  // namespace
}  // namespace framegraph::recording
