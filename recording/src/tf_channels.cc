#include "framegraph/recording/tf_channels.h"

#include <charconv>

#include "framegraph/core/str_cat.h"
#include "framegraph/recording/cdr.h"

namespace framegraph::recording {

using core::StrCat;

namespace {

// The field lines of each message, as in the ROS 2 .msg files (their comments left out), with
// every type fully qualified so no reader has to resolve names relative to a package.
constexpr std::string_view kTfMessageDefinition =
    "geometry_msgs/TransformStamped[] transforms\n"
    "\n"
    "================================================================================\n"
    "MSG: geometry_msgs/TransformStamped\n"
    "std_msgs/Header header\n"
    "string child_frame_id\n"
    "geometry_msgs/Transform transform\n"
    "\n"
    "================================================================================\n"
    "MSG: std_msgs/Header\n"
    "builtin_interfaces/Time stamp\n"
    "string frame_id\n"
    "\n"
    "================================================================================\n"
    "MSG: builtin_interfaces/Time\n"
    "int32 sec\n"
    "uint32 nanosec\n"
    "\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Transform\n"
    "geometry_msgs/Vector3 translation\n"
    "geometry_msgs/Quaternion rotation\n"
    "\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Vector3\n"
    "float64 x\n"
    "float64 y\n"
    "float64 z\n"
    "\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Quaternion\n"
    "float64 x 0\n"
    "float64 y 0\n"
    "float64 z 0\n"
    "float64 w 1\n";

std::string_view LastElement(std::string_view topic) {
  const std::size_t slash = topic.rfind('/');
  return slash == std::string_view::npos ? topic : topic.substr(slash + 1);
}

// rmw's "infinite" as rosbag2 (Humble) writes it.
constexpr std::int64_t kInfiniteSec = 2147483647;
constexpr std::uint64_t kInfiniteNsec = 4294967295;

void AppendDuration(std::string& out, const char* key, const std::optional<std::int64_t>& ns) {
  out += StrCat("  ", key, ":\n");
  if (!ns) {
    out += StrCat("    sec: ", std::to_string(kInfiniteSec), "\n    nsec: ", std::to_string(kInfiniteNsec), "\n");
    return;
  }
  out += StrCat("    sec: ", std::to_string(*ns / 1'000'000'000), "\n    nsec: ", std::to_string(*ns % 1'000'000'000),
                "\n");
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool ParseInt(std::string_view text, std::int64_t& out) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && end == text.data() + text.size();
}

/// An enum given as rmw's integer or its name (newer rosbag2 writes names).
template <typename E>
bool ParseEnum(std::string_view value, std::initializer_list<std::pair<std::string_view, E>> names, E& out) {
  std::int64_t n = 0;
  if (ParseInt(value, n)) {
    for (const auto& [name, e] : names) {
      if (static_cast<std::int64_t>(e) == n) {
        out = e;
        return true;
      }
    }
    return false;
  }
  for (const auto& [name, e] : names) {
    if (name == value) {
      out = e;
      return true;
    }
  }
  return false;
}

}  // namespace

std::string_view TfMessageDefinition() { return kTfMessageDefinition; }

std::string DdsTopicForMcapTopic(std::string_view mcap_topic) {
  if (!mcap_topic.empty() && mcap_topic.front() == '/') return StrCat("rt", mcap_topic);
  return std::string(mcap_topic);
}

std::string McapTopicForDdsTopic(std::string_view dds_topic) {
  if (dds_topic.substr(0, 3) == "rt/") return std::string(dds_topic.substr(2));
  return std::string(dds_topic);
}

bool IsStaticTfTopic(std::string_view topic) { return LastElement(topic) == "tf_static"; }
bool IsTfTopicName(std::string_view topic) {
  const std::string_view last = LastElement(topic);
  return last == "tf" || last == "tf_static";
}

std::optional<TfSchema> IdentifySchema(const mcap::Schema& schema) {
  if (schema.name == kTfMessageSchemaName) return TfSchema::kRosTfMessage;
  if (schema.name == kTransformBatchSchemaName) return TfSchema::kWireTransformBatch;
  return std::nullopt;
}

std::string ToOfferedQosYaml(std::span<const QosProfile> profiles) {
  std::string out;
  for (const QosProfile& p : profiles) {
    out += StrCat("- history: ", std::to_string(static_cast<int>(p.history)), "\n");
    out += StrCat("  depth: ", std::to_string(p.depth), "\n");
    out += StrCat("  reliability: ", std::to_string(static_cast<int>(p.reliability)), "\n");
    out += StrCat("  durability: ", std::to_string(static_cast<int>(p.durability)), "\n");
    AppendDuration(out, "deadline", p.deadline_ns);
    AppendDuration(out, "lifespan", p.lifespan_ns);
    out += StrCat("  liveliness: ", std::to_string(static_cast<int>(p.liveliness)), "\n");
    AppendDuration(out, "liveliness_lease_duration", p.liveliness_lease_ns);
    out += "  avoid_ros_namespace_conventions: false\n";
  }
  return out;
}

core::Result<std::vector<QosProfile>> ParseOfferedQosYaml(std::string_view yaml) {
  using P = QosProfile;
  std::vector<QosProfile> out;
  std::string nested;  // "deadline", "lifespan", "liveliness_lease_duration" while inside one
  std::int64_t nested_sec = 0;
  std::size_t line_number = 0;
  auto error = [&](std::string what) {
    return core::Error{core::ErrorCode::kParse,
                       StrCat("offered_qos_profiles line ", std::to_string(line_number), ": ", what),
                       core::ExtrapolationKind::kNone};
  };
  while (!yaml.empty()) {
    const std::size_t eol = yaml.find('\n');
    std::string_view line = yaml.substr(0, eol);
    yaml = eol == std::string_view::npos ? std::string_view() : yaml.substr(eol + 1);
    ++line_number;
    const std::size_t indent = line.find_first_not_of(' ');
    if (indent == std::string_view::npos || Trim(line).empty() || Trim(line) == "[]") continue;
    std::string_view content = line.substr(indent);
    bool top = indent == 0;
    if (content.substr(0, 2) == "- ") {
      out.emplace_back();
      out.back().depth = 0;
      nested.clear();
      content.remove_prefix(2);
    } else if (top) {
      return error(StrCat("expected \"- \" to start a profile, got \"", std::string(Trim(content)), "\""));
    }
    if (out.empty()) return error("a key before the first profile");
    const std::size_t colon = content.find(':');
    if (colon == std::string_view::npos) return error(StrCat("no ':' in \"", std::string(Trim(content)), "\""));
    const std::string_view key = Trim(content.substr(0, colon));
    const std::string_view value = Trim(content.substr(colon + 1));
    QosProfile& p = out.back();
    if (key == "sec" || key == "nsec") {
      std::int64_t n = 0;
      if (nested.empty() || !ParseInt(value, n)) return error(StrCat("unexpected ", std::string(key)));
      if (key == "sec") {
        nested_sec = n;
        continue;
      }
      std::optional<std::int64_t> ns;
      if (nested_sec < kInfiniteSec && nested_sec >= 0 && n >= 0) ns = nested_sec * 1'000'000'000 + n;
      if (nested == "deadline") p.deadline_ns = ns;
      if (nested == "lifespan") p.lifespan_ns = ns;
      if (nested == "liveliness_lease_duration") p.liveliness_lease_ns = ns;
      continue;
    }
    if (value.empty()) {  // a nested mapping follows
      nested = std::string(key);
      nested_sec = kInfiniteSec;
      continue;
    }
    nested.clear();
    bool ok = true;
    std::int64_t n = 0;
    if (key == "history") {
      ok = ParseEnum(value,
                     {{"system_default", P::History::kSystemDefault}, {"keep_last", P::History::kKeepLast},
                      {"keep_all", P::History::kKeepAll}, {"unknown", P::History::kUnknown}},
                     p.history);
    } else if (key == "depth") {
      ok = ParseInt(value, n) && n >= 0 && n <= UINT32_MAX;
      p.depth = static_cast<std::uint32_t>(n);
    } else if (key == "reliability") {
      ok = ParseEnum(value,
                     {{"system_default", P::Reliability::kSystemDefault}, {"reliable", P::Reliability::kReliable},
                      {"best_effort", P::Reliability::kBestEffort}, {"unknown", P::Reliability::kUnknown}},
                     p.reliability);
    } else if (key == "durability") {
      ok = ParseEnum(value,
                     {{"system_default", P::Durability::kSystemDefault},
                      {"transient_local", P::Durability::kTransientLocal}, {"volatile", P::Durability::kVolatile},
                      {"unknown", P::Durability::kUnknown}},
                     p.durability);
    } else if (key == "liveliness") {
      ok = ParseEnum(value,
                     {{"system_default", P::Liveliness::kSystemDefault}, {"automatic", P::Liveliness::kAutomatic},
                      {"manual_by_topic", P::Liveliness::kManualByTopic}, {"unknown", P::Liveliness::kUnknown}},
                     p.liveliness);
    }  // other keys (avoid_ros_namespace_conventions, ...) carry nothing a replay uses
    if (!ok) return error(StrCat("bad value \"", std::string(value), "\" for ", std::string(key)));
  }
  return out;
}

QosProfile DefaultTfQos(bool is_static) {
  QosProfile p;
  p.history = QosProfile::History::kKeepLast;
  p.depth = is_static ? 1 : 100;
  p.reliability = QosProfile::Reliability::kReliable;
  p.durability = is_static ? QosProfile::Durability::kTransientLocal : QosProfile::Durability::kVolatile;
  return p;
}

namespace {

/// One transform as a set request; `T` is RosTransformStamped or WireStampedTransform (same
/// fields, other names for the frames).
template <typename T>
core::SetRequest ToSet(T& t, std::string parent, std::string child, bool is_static, std::string authority) {
  core::SetRequest s;
  s.parent = std::move(parent);
  s.child = std::move(child);
  s.stamp = core::FromNanoseconds(std::int64_t{t.stamp.sec} * 1'000'000'000 + std::int64_t{t.stamp.nanosec});
  s.is_static = is_static;
  s.p_PoCo_P = {t.tx, t.ty, t.tz};
  s.q_PC = {t.qw, t.qx, t.qy, t.qz};
  s.authority = std::move(authority);
  return s;
}

}  // namespace

core::Result<std::vector<core::SetRequest>> DecodeTransforms(TfSchema schema, std::span<const std::uint8_t> payload,
                                                             bool is_static, std::string_view topic) {
  std::vector<core::SetRequest> out;
  if (schema == TfSchema::kRosTfMessage) {
    core::Result<RosTfMessage> m = DecodeRosTfMessage(payload);
    if (!m) return m.error();
    out.reserve(m->transforms.size());
    for (RosTransformStamped& t : m->transforms) {
      out.push_back(ToSet(t, std::move(t.frame_id), std::move(t.child_frame_id), is_static, std::string(topic)));
    }
    return out;
  }
  core::Result<WireTransformBatch> b = DecodeWireTransformBatch(payload);
  if (!b) return b.error();
  out.reserve(b->transforms.size());
  for (WireStampedTransform& t : b->transforms) {
    out.push_back(ToSet(t, std::move(t.parent_frame), std::move(t.child_frame), is_static, b->authority));
  }
  return out;
}

}  // namespace framegraph::recording
