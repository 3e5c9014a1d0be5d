#include "replay_command.h"

#include <algorithm>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include <dds/dds.h>

#include "framegraph.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/recording/mapped_file.h"
#include "framegraph/recording/mcap_reader.h"
#include "framegraph/recording/tf_channels.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"
#include "progress.h"
#include "ros2_tf.h"

namespace framegraph::cli {
namespace {

using recording::QosProfile;

/// Largest TRANSIENT_LOCAL history a replay keeps per static topic: every distinct static message
/// of the recording up to this many stays available to late joiners.
constexpr std::uint32_t kMaxStaticDepth = 10000;

/// One recorded channel being replayed, and the DDS writer it goes out on.
struct ReplayChannel {
  std::uint16_t id = 0;
  std::string mcap_topic;
  std::string dds_topic;
  recording::TfSchema schema = recording::TfSchema::kRosTfMessage;
  bool is_static = false;
  std::vector<QosProfile> offered;
  std::uint64_t static_messages = 0;  // distinct ones, for the TRANSIENT_LOCAL depth
  transport::Entity topic;
  transport::Entity writer;
};

/// The writer QoS for a channel: what its publishers offered (rosbag2's offered_qos_profiles),
/// else tf2_ros's for the topic. A static channel keeps every static message it replays.
transport::Qos WriterQos(const ReplayChannel& c) {
  bool reliable = true;
  bool transient_local = c.is_static;
  if (!c.offered.empty()) {
    reliable = std::any_of(c.offered.begin(), c.offered.end(),
                           [](const QosProfile& p) { return p.reliability != QosProfile::Reliability::kBestEffort; });
  }
  transport::Qos qos;
  if (reliable) {
    qos.Reliable();
  } else {
    qos.BestEffort();
  }
  if (transient_local) {
    const auto depth = static_cast<std::int32_t>(std::clamp<std::uint64_t>(c.static_messages, 1, kMaxStaticDepth));
    qos.TransientLocal(depth).KeepLast(depth);
  } else {
    qos.Volatile().KeepLast(100);
  }
  if (c.schema == recording::TfSchema::kRosTfMessage) qos.Xcdr1().NoAutodispose();
  return qos;
}

/// Decodes one recorded message and writes it on its channel's typed writer.
core::Status Publish(const ReplayChannel& c, const recording::mcap::MessageView& m) {
  core::Result<std::vector<core::SetRequest>> sets = recording::DecodeTransforms(c.schema, m.data, c.is_static, c.mcap_topic);
  if (!sets) {
    return core::Error{core::ErrorCode::kParse,
                       core::StrCat("Message record at offset ", std::to_string(m.offset), " on ", c.mcap_topic, ": ",
                                    sets.error().message),
                       core::ExtrapolationKind::kNone};
  }
  dds_return_t rc = 0;
  if (c.schema == recording::TfSchema::kRosTfMessage) {
    const transport::RosTfMessage message(*sets);
    rc = dds_write(c.writer.get(), &message.get());
  } else {
    const std::string authority = sets->empty() ? std::string() : sets->front().authority;
    const transport::WireTransformBatch batch(authority, *sets);
    rc = dds_write(c.writer.get(), &batch.get());
  }
  if (rc < 0) return core::InvalidArgument(core::StrCat("dds_write on ", c.dds_topic, ": ", dds_strretcode(rc)));
  return core::Ok{};
}

std::string Clock(std::uint64_t ns) {
  const std::uint64_t s = ns / 1'000'000'000;
  char text[32];
  std::snprintf(text, sizeof text, "%llu:%02llu:%02llu", static_cast<unsigned long long>(s / 3600),
                static_cast<unsigned long long>(s / 60 % 60), static_cast<unsigned long long>(s % 60));
  return text;
}

}  // namespace

CLI::App* ReplayCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "replay",
      "Publish a recording back on its DDS topics (/tf -> rt/tf, framegraph/tf -> framegraph/tf, ...) at its "
      "recorded pace: every static transform first, on TRANSIENT_LOCAL writers that keep them available to late "
      "joiners for as long as the replay runs.");
  app->add_option("FILE", file_, "The .mcap recording")->required();
  app->add_option("--rate", rate_, "Speed factor (2 = twice as fast)")->capture_default_str()->check(
      CLI::Range(0.001, 1000.0));
  app->add_flag("--loop", loop_, "Start over at the end, until Ctrl-C");
  app->add_option("--start", start_s_, "Skip the first S seconds of the recording (statics are still published)")
      ->check(CLI::NonNegativeNumber);
  flags_.Add(app, "Seconds to wait for subscribers before the first dynamic message");
  app->footer(
      "Stamps are replayed as recorded (no rewriting to the current time). Progress is shown on a terminal only.\n"
      "Example:\n"
      "  framegraph replay run1.mcap --domain 0 --rate 2\n"
      "Exit status: 0 when replayed (or stopped), 1 on a bad file or a DDS error, 2 on usage errors.");
  return app;
}

int ReplayCommand::Run() {
  InstallStopHandler();
  core::Result<recording::MappedFile> file = recording::MappedFile::Open(file_);
  if (!file) {
    std::cerr << "framegraph replay: " << file.error().message << '\n';
    return 1;
  }
  core::Result<recording::McapReader> reader = recording::McapReader::Open(file->bytes());
  if (!reader) {
    std::cerr << "framegraph replay: " << file_ << ": " << reader.error().message << '\n';
    return 1;
  }
  const recording::McapSummary& summary = reader->summary();
  if (!summary.present || !summary.statistics) {
    std::cerr << "framegraph replay: " << file_ << ": the file has no summary (chunk index and statistics), which replay "
                 "needs to seek; `framegraph lookup --mcap` and `batch --local --mcap` read it from the start\n";
    return 1;
  }

  // The channels to replay: transform schemas only. The participant is declared first so that
  // the channels' entities are deleted before it.
  std::optional<transport::Participant> participant;
  std::map<std::uint16_t, ReplayChannel> channels;
  std::set<std::string> skipped;
  bool dedupe_latched = false;
  for (const recording::mcap::MetadataIndex& index : summary.metadata_indexes) {
    core::Result<recording::mcap::Metadata> m = reader->ReadMetadata(index);
    if (m && m->name == recording::kFramegraphMetadataName && m->metadata.count(recording::kLatchedRepeatsKey) != 0) {
      dedupe_latched = true;
    }
  }
  for (const auto& [id, channel] : summary.channels) {
    const auto schema = summary.schemas.find(channel.schema_id);
    const std::optional<recording::TfSchema> kind =
        schema != summary.schemas.end() ? recording::IdentifySchema(schema->second) : std::nullopt;
    if (!kind || channel.message_encoding != recording::kMessageEncoding) {
      skipped.insert(channel.topic);
      continue;
    }
    ReplayChannel c;
    c.id = id;
    c.mcap_topic = channel.topic;
    c.dds_topic = recording::DdsTopicForMcapTopic(channel.topic);
    c.schema = *kind;
    c.is_static = recording::IsStaticTfTopic(channel.topic);
    if (const auto qos = channel.metadata.find(recording::kOfferedQosKey); qos != channel.metadata.end()) {
      core::Result<std::vector<QosProfile>> offered = recording::ParseOfferedQosYaml(qos->second);
      if (!offered) {
        std::cerr << "framegraph replay: " << file_ << ": channel " << channel.topic << ": " << offered.error().message << '\n';
        return 1;
      }
      c.offered = std::move(*offered);
      // TRANSIENT_LOCAL publishers make a static topic, whatever its name.
      if (std::any_of(c.offered.begin(), c.offered.end(), [](const QosProfile& p) {
            return p.durability == QosProfile::Durability::kTransientLocal;
          })) {
        c.is_static = true;
      }
    }
    channels.emplace(id, std::move(c));
  }
  if (!skipped.empty()) {
    std::string list;
    for (const std::string& t : skipped) list += core::StrCat(list.empty() ? "" : ", ", t);
    std::cerr << "framegraph replay: not replaying channels that are not transforms: " << list << '\n';
  }
  std::set<std::uint16_t> static_ids, dynamic_ids;
  for (auto& [id, c] : channels) (c.is_static ? static_ids : dynamic_ids).insert(id);

  // The statics, each once (a file from `framegraph record` repeats them in every chunk).
  std::vector<recording::mcap::MessageView> statics;
  if (!static_ids.empty()) {
    std::set<std::pair<std::uint16_t, std::uint32_t>> seen;
    recording::McapReader::IndexedQuery q;
    q.channels = static_ids;
    const core::Status s = reader->ReadIndexed(q, [&](const recording::mcap::MessageView& m) {
      if (!dedupe_latched || seen.emplace(m.channel_id, m.sequence).second) {
        statics.push_back(m);
        ++channels.at(m.channel_id).static_messages;
      }
      return core::Status(core::Ok{});
    });
    if (!s) {
      std::cerr << "framegraph replay: " << file_ << ": " << s.error().message << '\n';
      return 1;
    }
  }

  const std::uint64_t first_log = summary.statistics->message_start_time;
  const std::uint64_t last_log = summary.statistics->message_end_time;
  const std::uint64_t start_log = first_log + static_cast<std::uint64_t>(start_s_ * 1e9);
  try {
    participant.emplace(static_cast<dds_domainid_t>(flags_.domain), flags_.cyclone_config);
    for (auto& [id, c] : channels) {
      const bool ros = c.schema == recording::TfSchema::kRosTfMessage;
      c.topic = transport::CreateTopic(
          participant->get(), ros ? &tf2_msgs_msg_dds__TFMessage__desc : &framegraph_wire_TransformBatch_desc,
          c.dds_topic.c_str());
      const transport::Qos qos = WriterQos(c);
      c.writer = transport::Entity(dds_create_writer(participant->get(), c.topic.get(), qos.get(), nullptr),
                                   core::StrCat("dds_create_writer(", c.dds_topic, ")"));
    }
    for (const recording::mcap::MessageView& m : statics) {
      if (core::Status s = Publish(channels.at(m.channel_id), m); !s) throw std::runtime_error(s.error().message);
    }
    if (!statics.empty()) {
      std::cerr << "framegraph replay: " << statics.size()
                << " static messages published (TRANSIENT_LOCAL, kept while the replay runs)\n";
    }

    // Give subscribers a moment to match, so the first dynamic messages are not sent into the void.
    const auto match_deadline = std::chrono::steady_clock::now() + flags_.timeout();
    for (const std::uint16_t id : dynamic_ids) {
      dds_publication_matched_status_t status{};
      while (dds_get_publication_matched_status(channels.at(id).writer.get(), &status) == DDS_RETCODE_OK &&
             status.current_count == 0 && std::chrono::steady_clock::now() < match_deadline && !StopRequested()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }

    Progress progress("replaying");
    std::uint64_t sent = 0, bytes = 0;
    const std::string total_time = Clock(last_log > start_log ? last_log - start_log : 0);
    bool stopped = false;
    do {
      // The recording's pace: message k goes out (log_k - log_first) / rate after the first.
      bool first = true;
      std::uint64_t pass_first_log = 0;
      std::chrono::steady_clock::time_point pass_start;
      recording::McapReader::IndexedQuery q;
      q.channels = dynamic_ids;
      q.start_time = start_log;
      if (dynamic_ids.empty()) break;
      const core::Status s = reader->ReadIndexed(q, [&](const recording::mcap::MessageView& m) -> core::Status {
        if (first) {
          first = false;
          pass_first_log = m.log_time;
          pass_start = std::chrono::steady_clock::now();
        }
        const std::uint64_t offset = m.log_time > pass_first_log ? m.log_time - pass_first_log : 0;
        const auto due = pass_start + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(offset) / rate_));
        if (!SleepUntil(due)) {
          stopped = true;
          return core::Error{core::ErrorCode::kTimeout, "stopped", core::ExtrapolationKind::kNone};
        }
        if (core::Status p = Publish(channels.at(m.channel_id), m); !p) return p;
        ++sent;
        bytes += m.data.size();
        progress.Update(sent, bytes, core::StrCat(Clock(m.log_time - std::min(m.log_time, start_log)), " of ", total_time));
        return core::Ok{};
      });
      if (!s && !stopped) throw std::runtime_error(s.error().message);
    } while (loop_ && !stopped && !StopRequested());
    progress.Finish();
    // RELIABLE delivery of the last samples needs the writers alive a little longer.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    std::cerr << "framegraph replay: " << file_ << ": " << sent << " dynamic messages ("
              << Fixed(static_cast<double>(bytes) / 1e6, 3) << " MB) at rate " << rate_ << (stopped ? ", stopped" : "")
              << '\n';
  } catch (const std::exception& e) {
    std::cerr << "framegraph replay: " << file_ << ": " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
