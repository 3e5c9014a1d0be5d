#include "framegraph/recording/tf_channels.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/recording/cdr.h"

namespace framegraph::recording {
namespace {

using ::testing::HasSubstr;

TEST(TfChannelsTest, RosTopicNames) {
  EXPECT_EQ(DdsTopicForMcapTopic("/tf"), "rt/tf");
  EXPECT_EQ(DdsTopicForMcapTopic("/robot1/tf_static"), "rt/robot1/tf_static");
  EXPECT_EQ(DdsTopicForMcapTopic("framegraph/tf"), "framegraph/tf");
  EXPECT_EQ(McapTopicForDdsTopic("rt/tf_static"), "/tf_static");
  EXPECT_EQ(McapTopicForDdsTopic("framegraph/tf_static"), "framegraph/tf_static");
  for (const TfTopic& t : kTfTopics) EXPECT_EQ(McapTopicForDdsTopic(t.dds_topic), t.mcap_topic);
  EXPECT_TRUE(IsStaticTfTopic("/tf_static"));
  EXPECT_TRUE(IsStaticTfTopic("/robot1/tf_static"));
  EXPECT_TRUE(IsStaticTfTopic("framegraph/tf_static"));
  EXPECT_FALSE(IsStaticTfTopic("/tf"));
  EXPECT_FALSE(IsStaticTfTopic("/tf_static_not"));
  EXPECT_TRUE(IsTfTopicName("/robot1/tf"));
  EXPECT_FALSE(IsTfTopicName("/tfx"));
}

// rosbag2's layout: root definition, then per dependency a blank line, 80 '=', "MSG: pkg/Type".
TEST(TfChannelsTest, TfMessageDefinitionHasEveryDependencyInRosbag2Layout) {
  const std::string text(TfMessageDefinition());
  EXPECT_EQ(text.rfind("geometry_msgs/TransformStamped[] transforms\n", 0), 0u);
  const std::string separator = "\n" + std::string(80, '=') + "\nMSG: ";
  std::vector<std::string> sections;
  for (std::size_t at = text.find(separator); at != std::string::npos; at = text.find(separator, at + 1)) {
    const std::size_t name = at + separator.size();
    sections.push_back(text.substr(name, text.find('\n', name) - name));
  }
  EXPECT_EQ(sections, (std::vector<std::string>{"geometry_msgs/TransformStamped", "std_msgs/Header",
                                                "builtin_interfaces/Time", "geometry_msgs/Transform",
                                                "geometry_msgs/Vector3", "geometry_msgs/Quaternion"}));
  EXPECT_THAT(text, HasSubstr("MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"));
  // The embedded IDL is the wire contract.
  EXPECT_THAT(std::string(FramegraphIdl()), HasSubstr("@final struct TransformBatch {"));
}

TEST(TfChannelsTest, OfferedQosYamlRoundTripsAndReadsRosbag2Spellings) {
  QosProfile a = DefaultTfQos(true);
  QosProfile b = DefaultTfQos(false);
  b.deadline_ns = 1'500'000'000;
  b.liveliness = QosProfile::Liveliness::kManualByTopic;
  const std::vector<QosProfile> profiles = {a, b};
  const std::string yaml = ToOfferedQosYaml(profiles);
  EXPECT_THAT(yaml, HasSubstr("- history: 1\n  depth: 1\n  reliability: 1\n  durability: 1\n  deadline:\n"
                              "    sec: 2147483647\n    nsec: 4294967295\n"));
  core::Result<std::vector<QosProfile>> parsed = ParseOfferedQosYaml(yaml);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_EQ(*parsed, profiles);

  // Newer rosbag2: names instead of numbers, and rmw's 64-bit infinity.
  const std::string jazzy =
      "- history: keep_last\n  depth: 1\n  reliability: reliable\n  durability: transient_local\n"
      "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n"
      "  liveliness: automatic\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
      "  avoid_ros_namespace_conventions: false\n";
  parsed = ParseOfferedQosYaml(jazzy);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  ASSERT_EQ(parsed->size(), 1u);
  EXPECT_EQ((*parsed)[0], a);

  EXPECT_TRUE(ParseOfferedQosYaml("").ok());
  EXPECT_TRUE(ParseOfferedQosYaml("[]").ok());
  core::Result<std::vector<QosProfile>> bad = ParseOfferedQosYaml("- history: 1\n  durability: sometimes\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "offered_qos_profiles line 2: bad value \"sometimes\" for durability");
  EXPECT_FALSE(ParseOfferedQosYaml("history: 1\n").ok());
}

TEST(TfChannelsTest, DecodeTransformsMapsBothTypesToSetRequests) {
  RosTfMessage m;
  m.transforms.push_back({{-2, 300000000}, "map", "odom", 1, 2, 3, 0.1, 0.2, 0.3, 0.9});
  core::Result<std::vector<core::SetRequest>> ros =
      DecodeTransforms(TfSchema::kRosTfMessage, EncodeRosTfMessage(m), false, "/tf");
  ASSERT_TRUE(ros.ok());
  ASSERT_EQ(ros->size(), 1u);
  const core::SetRequest& r = (*ros)[0];
  EXPECT_EQ(r.parent, "map");
  EXPECT_EQ(r.child, "odom");
  EXPECT_EQ(core::ToNanoseconds(r.stamp), -1'700'000'000);
  EXPECT_EQ(r.p_PoCo_P, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(r.q_PC, (core::QuaternionWxyz{0.9, 0.1, 0.2, 0.3}));  // ROS x,y,z,w to w,x,y,z
  EXPECT_FALSE(r.is_static);
  EXPECT_EQ(r.authority, "/tf");

  WireTransformBatch b;
  b.authority = "demo";
  b.transforms.push_back({{5, 6}, "base", "laser", 1, 0, 0, 0.5, 0.5, 0.5, 0.5});
  core::Result<std::vector<core::SetRequest>> fg =
      DecodeTransforms(TfSchema::kWireTransformBatch, EncodeWireTransformBatch(b), true, "framegraph/tf_static");
  ASSERT_TRUE(fg.ok());
  EXPECT_EQ((*fg)[0].authority, "demo");
  EXPECT_TRUE((*fg)[0].is_static);
  EXPECT_EQ(core::ToNanoseconds((*fg)[0].stamp), 5'000'000'006);
}

}  // namespace
}  // namespace framegraph::recording
