#pragma once

// What framegraph records and how it describes it in MCAP: the transform topics, their schemas,
// the ROS-2 topic naming, rosbag2's offered_qos_profiles metadata, and the mapping from a
// recorded payload to core::SetRequests. docs/recording.md explains the choices.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "framegraph/core/requests.h"
#include "framegraph/core/result.h"
#include "framegraph/recording/mcap_format.h"

namespace framegraph::recording {

/// The MCAP profile framegraph writes.
inline constexpr const char* kProfile = "ros2";
inline constexpr const char* kMessageEncoding = "cdr";

/// ROS 2's TFMessage: schema encoding "ros2msg", its full definition (kTfMessageDefinition).
inline constexpr const char* kTfMessageSchemaName = "tf2_msgs/msg/TFMessage";
inline constexpr const char* kTfMessageSchemaEncoding = "ros2msg";
/// framegraph's TransformBatch: schema encoding "omgidl", the text of idl/framegraph.idl.
inline constexpr const char* kTransformBatchSchemaName = "framegraph::wire::TransformBatch";
inline constexpr const char* kTransformBatchSchemaEncoding = "omgidl";

/// The concatenated ros2msg definition of tf2_msgs/msg/TFMessage and everything it uses, in
/// rosbag2's layout: the root message, then for each dependency a line of 80 '=', "MSG: pkg/Type"
/// and its definition.
std::string_view TfMessageDefinition();
/// idl/framegraph.idl, embedded at build time.
std::string_view FramegraphIdl();

enum class TfSchema { kRosTfMessage, kWireTransformBatch };

/// A topic framegraph records by default.
struct TfTopic {
  const char* dds_topic;   ///< e.g. "rt/tf"
  const char* mcap_topic;  ///< e.g. "/tf" (ROS 2 name) or "framegraph/tf"
  TfSchema schema;
  bool is_static;  ///< TRANSIENT_LOCAL: its latest messages are repeated in every chunk
};
inline constexpr std::array<TfTopic, 4> kTfTopics = {{
    {"rt/tf", "/tf", TfSchema::kRosTfMessage, false},
    {"rt/tf_static", "/tf_static", TfSchema::kRosTfMessage, true},
    {"framegraph/tf", "framegraph/tf", TfSchema::kWireTransformBatch, false},
    {"framegraph/tf_static", "framegraph/tf_static", TfSchema::kWireTransformBatch, true},
}};

/// ROS 2 names its DDS topics "rt" + the ROS name (rmw_cyclonedds): "/tf" <-> "rt/tf". Names
/// without a leading '/' are not ROS topics and are the same on both sides.
std::string DdsTopicForMcapTopic(std::string_view mcap_topic);
std::string McapTopicForDdsTopic(std::string_view dds_topic);
/// Whether a topic carries static transforms: its last path element is "tf_static".
bool IsStaticTfTopic(std::string_view topic);
/// Whether a topic is a transform topic by name: its last path element is "tf" or "tf_static".
bool IsTfTopicName(std::string_view topic);

/// Which of the two types a schema describes (by name; the CDR layout is fixed by the name).
std::optional<TfSchema> IdentifySchema(const mcap::Schema& schema);

/// One endpoint's QoS as rosbag2 writes it in the channel metadata "offered_qos_profiles".
/// Enum values are rmw's (rmw/types.h); an infinite duration is nullopt.
struct QosProfile {
  enum class History { kSystemDefault = 0, kKeepLast = 1, kKeepAll = 2, kUnknown = 3 };
  enum class Reliability { kSystemDefault = 0, kReliable = 1, kBestEffort = 2, kUnknown = 3 };
  enum class Durability { kSystemDefault = 0, kTransientLocal = 1, kVolatile = 2, kUnknown = 3 };
  enum class Liveliness { kSystemDefault = 0, kAutomatic = 1, kManualByTopic = 3, kUnknown = 4 };
  History history = History::kKeepLast;
  std::uint32_t depth = 0;
  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kVolatile;
  std::optional<std::int64_t> deadline_ns;
  std::optional<std::int64_t> lifespan_ns;
  Liveliness liveliness = Liveliness::kAutomatic;
  std::optional<std::int64_t> liveliness_lease_ns;
  friend bool operator==(const QosProfile&, const QosProfile&) = default;
};
inline constexpr const char* kOfferedQosKey = "offered_qos_profiles";
/// The YAML list rosbag2 (Humble) writes: integer enums, infinite durations as
/// {sec: 2147483647, nsec: 4294967295}.
std::string ToOfferedQosYaml(std::span<const QosProfile> profiles);
/// Reads rosbag2's YAML, integer or string enums ("transient_local") and either spelling of
/// infinity. Errors (kParse) name the line.
core::Result<std::vector<QosProfile>> ParseOfferedQosYaml(std::string_view yaml);
/// What tf2_ros offers on `topic` (TF2_REFERENCE.md §4), for when discovery told nothing.
QosProfile DefaultTfQos(bool is_static);

/// The transforms one recorded payload holds, as core set requests (raw quaternions: Execute
/// validates them). ROS samples get `topic` as their authority, as framegraphd gives them.
core::Result<std::vector<core::SetRequest>> DecodeTransforms(TfSchema schema, std::span<const std::uint8_t> payload,
                                                             bool is_static, std::string_view topic);

/// The writer's Metadata record name and the key that announces latched repeats.
inline constexpr const char* kFramegraphMetadataName = "framegraph";
inline constexpr const char* kLatchedRepeatsKey = "latched_repeats";

}  // namespace framegraph::recording
