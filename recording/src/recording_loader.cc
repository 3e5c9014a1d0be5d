#include "framegraph/recording/recording_loader.h"

#include <algorithm>
#include <map>
#include <set>

#include "framegraph/core/requests.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/recording/mapped_file.h"
#include "framegraph/recording/mcap_reader.h"
#include "framegraph/recording/tf_channels.h"

namespace framegraph::recording {

using core::StrCat;

namespace {

constexpr std::size_t kMaxReportedRejections = 5;

core::Error ParseError(std::string message) {
  return core::Error{core::ErrorCode::kParse, std::move(message), core::ExtrapolationKind::kNone};
}

/// How the loader treats one channel.
struct ChannelPlan {
  bool transforms = false;  // false: skipped
  TfSchema schema = TfSchema::kRosTfMessage;
  bool is_static = false;
  std::string topic;
};

/// Walks the recording's transform messages, decoded, once per call (the loader makes two
/// passes: one to size the cache, one to fill the graph).
class TransformScan {
 public:
  TransformScan(const McapReader& reader, bool dedupe_latched) : reader_(reader), dedupe_latched_(dedupe_latched) {}

  template <typename OnTransforms>
  core::Status Run(LoadReport& report, OnTransforms&& on_transforms) {
    std::map<std::uint16_t, mcap::Schema> schemas;
    std::map<std::uint16_t, ChannelPlan> plans;
    std::set<std::pair<std::uint16_t, std::uint32_t>> seen_latched;
    std::set<std::string> other_topics;
    McapReader::Visitor visitor;
    visitor.on_schema = [&](const mcap::Schema& s) -> core::Status {
      schemas[s.id] = s;
      return core::Ok{};
    };
    visitor.on_channel = [&](const mcap::Channel& c) -> core::Status {
      core::Result<ChannelPlan> plan = Plan(c, schemas);
      if (!plan) return plan.error();
      plans[c.id] = std::move(*plan);
      return core::Ok{};
    };
    visitor.on_message = [&](const mcap::MessageView& m) -> core::Status {
      const auto found = plans.find(m.channel_id);  // the reader has checked it is defined
      if (found == plans.end()) return ParseError("internal: a message on an unplanned channel");
      const ChannelPlan& plan = found->second;
      if (!plan.transforms) {
        ++report.other_messages;
        other_topics.insert(plan.topic);
        return core::Ok{};
      }
      if (dedupe_latched_ && plan.is_static && !seen_latched.emplace(m.channel_id, m.sequence).second) {
        ++report.latched_repeats;
        return core::Ok{};
      }
      core::Result<std::vector<core::SetRequest>> sets = DecodeTransforms(plan.schema, m.data, plan.is_static, plan.topic);
      if (!sets) {
        return ParseError(StrCat("Message record at offset ", std::to_string(m.offset), " on ", plan.topic, " (log time ",
                                 std::to_string(m.log_time), "): ", sets.error().message));
      }
      ++report.messages;
      if (report.first_log_time == 0 || m.log_time < report.first_log_time) report.first_log_time = m.log_time;
      report.last_log_time = std::max(report.last_log_time, m.log_time);
      on_transforms(*sets);
      return core::Ok{};
    };
    if (core::Status s = reader_.ReadAll(visitor); !s) return s;
    report.other_topics.assign(other_topics.begin(), other_topics.end());
    return core::Ok{};
  }

 private:
  static core::Result<ChannelPlan> Plan(const mcap::Channel& c, const std::map<std::uint16_t, mcap::Schema>& schemas) {
    ChannelPlan plan;
    plan.topic = c.topic;
    plan.is_static = IsStaticTfTopic(c.topic);
    const auto schema = schemas.find(c.schema_id);
    const std::optional<TfSchema> kind = schema != schemas.end() ? IdentifySchema(schema->second) : std::nullopt;
    if (!kind) {
      if (!IsTfTopicName(c.topic)) return plan;  // some other topic: skipped
      const std::string described =
          schema != schemas.end() ? StrCat("'", schema->second.name, "' (encoding '", schema->second.encoding, "')")
                                  : std::string("no schema");
      return ParseError(StrCat("unknown schema: Channel record at offset ", std::to_string(c.offset), " puts topic ",
                               c.topic, " in ", described, ", not ", kTfMessageSchemaName, " or ",
                               kTransformBatchSchemaName));
    }
    if (c.message_encoding != kMessageEncoding) {
      return ParseError(StrCat("Channel record at offset ", std::to_string(c.offset), " (", c.topic,
                               ") has message encoding '", c.message_encoding, "', not cdr"));
    }
    plan.transforms = true;
    plan.schema = *kind;
    return plan;
  }

  const McapReader& reader_;
  bool dedupe_latched_;
};

/// Whether the writer announced that it repeats latched messages in every chunk.
bool AnnouncesLatchedRepeats(const McapReader& reader) {
  for (const mcap::MetadataIndex& index : reader.summary().metadata_indexes) {
    if (index.name != kFramegraphMetadataName) continue;
    core::Result<mcap::Metadata> m = reader.ReadMetadata(index);
    if (m && m->metadata.count(kLatchedRepeatsKey) != 0) return true;
  }
  return false;
}

}  // namespace

core::Result<LoadedRecording> LoadRecording(std::span<const std::uint8_t> file, const LoadOptions& options) {
  core::Result<McapReader> reader = McapReader::Open(file);
  if (!reader) return reader.error();
  TransformScan scan(*reader, AnnouncesLatchedRepeats(*reader));

  // Pass 1: the dynamic stamps' span, which sizes the cache.
  LoadReport sizing;
  bool any_dynamic = false;
  std::int64_t first = 0, last = 0;
  core::Status sized = scan.Run(sizing, [&](const std::vector<core::SetRequest>& sets) {
    for (const core::SetRequest& s : sets) {
      if (s.is_static) continue;
      const std::int64_t t = core::ToNanoseconds(s.stamp);
      first = any_dynamic ? std::min(first, t) : t;
      last = any_dynamic ? std::max(last, t) : t;
      any_dynamic = true;
    }
  });
  if (!sized) return sized.error();

  LoadedRecording out;
  LoadReport& report = out.report;
  report.cache_time = options.cache_time.value_or(core::Duration(last - first) + std::chrono::seconds(1));
  if (report.cache_time <= core::Duration::zero()) return core::InvalidArgument("cache time must be positive");
  report.first_stamp = core::FromNanoseconds(first);
  report.last_stamp = core::FromNanoseconds(last);
  core::FrameGraphOptions graph_options;
  graph_options.cache_time = report.cache_time;
  out.graph = std::make_unique<core::FrameGraph>(graph_options);

  // Pass 2: every transform into the graph, through the one Execute every transport uses.
  core::FrameGraph& graph = *out.graph;
  core::Status filled = scan.Run(report, [&](const std::vector<core::SetRequest>& sets) {
    for (const core::SetRequest& s : sets) {
      const core::Reply reply = core::Execute(graph, core::Request(s));
      if (const auto* e = std::get_if<core::Error>(&reply)) {
        if (report.rejections.size() < kMaxReportedRejections) {
          report.rejections.push_back(StrCat(s.parent, " -> ", s.child, ": ", e->message));
        }
        ++report.rejected;
        continue;
      }
      ++report.transforms;
    }
  });
  if (!filled) return filled.error();
  return out;
}

core::Result<LoadedRecording> LoadRecordingFile(const std::string& path, const LoadOptions& options) {
  core::Result<MappedFile> file = MappedFile::Open(path);
  if (!file) return file.error();
  core::Result<LoadedRecording> loaded = LoadRecording(file->bytes(), options);
  if (!loaded) {
    core::Error e = std::move(loaded).error();
    e.message = StrCat(path, ": ", e.message);
    return e;
  }
  return loaded;
}

}  // namespace framegraph::recording
