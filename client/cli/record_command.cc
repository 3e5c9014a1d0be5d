#include "record_command.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

#include <dds/dds.h>

#include "framegraph.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/recording/mcap_writer.h"
#include "framegraph/recording/tf_channels.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "progress.h"
#include "ros2_tf.h"

namespace framegraph::cli {
namespace {

using recording::QosProfile;

/// How deep each recorder reader's history is. Bounded (the recorder never holds more than this
/// many samples per topic, a few MB) and never pushes back on publishers, which a KEEP_ALL reader
/// would slow down. It is the slack for a recorder thread that is not scheduled: at 1 kHz ten
/// seconds, at the ~30 k msg/s a single publisher reaches on loopback a third of a second
/// (measured: depth 1000 lost 10-14% at 20-26 k msg/s on the loaded 2-core VM, 10000 lost 0.3-5.6%
/// at 22-40 k msg/s, the rest at the publishers' own KEEP_LAST 100; docs/recording.md).
constexpr std::int32_t kReaderDepth = 10000;

std::optional<std::int64_t> Finite(dds_duration_t d) {
  if (d == DDS_INFINITY) return std::nullopt;
  return d;
}

/// What the publishers matched on `reader` offer, from DDS discovery, in rosbag2's terms.
std::vector<QosProfile> OfferedQos(dds_entity_t reader) {
  std::vector<QosProfile> out;
  dds_instance_handle_t handles[64];
  const dds_return_t n = dds_get_matched_publications(reader, handles, 64);
  for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 64); ++i) {
    dds_builtintopic_endpoint_t* endpoint = dds_get_matched_publication_data(reader, handles[i]);
    if (endpoint == nullptr) continue;
    QosProfile p;
    dds_history_kind_t history = DDS_HISTORY_KEEP_LAST;
    std::int32_t depth = 1;
    if (dds_qget_history(endpoint->qos, &history, &depth)) {
      p.history = history == DDS_HISTORY_KEEP_ALL ? QosProfile::History::kKeepAll : QosProfile::History::kKeepLast;
      p.depth = history == DDS_HISTORY_KEEP_ALL ? 0 : static_cast<std::uint32_t>(std::max(depth, 0));
    }
    dds_reliability_kind_t reliability = DDS_RELIABILITY_RELIABLE;
    dds_duration_t blocking = 0;
    if (dds_qget_reliability(endpoint->qos, &reliability, &blocking)) {
      p.reliability = reliability == DDS_RELIABILITY_BEST_EFFORT ? QosProfile::Reliability::kBestEffort
                                                                 : QosProfile::Reliability::kReliable;
    }
    dds_durability_kind_t durability = DDS_DURABILITY_VOLATILE;
    if (dds_qget_durability(endpoint->qos, &durability)) {
      p.durability = durability == DDS_DURABILITY_VOLATILE ? QosProfile::Durability::kVolatile
                                                           : QosProfile::Durability::kTransientLocal;
    }
    dds_duration_t d = DDS_INFINITY;
    if (dds_qget_deadline(endpoint->qos, &d)) p.deadline_ns = Finite(d);
    if (dds_qget_lifespan(endpoint->qos, &d)) p.lifespan_ns = Finite(d);
    dds_liveliness_kind_t liveliness = DDS_LIVELINESS_AUTOMATIC;
    if (dds_qget_liveliness(endpoint->qos, &liveliness, &d)) {
      p.liveliness = liveliness == DDS_LIVELINESS_MANUAL_BY_TOPIC ? QosProfile::Liveliness::kManualByTopic
                                                                  : QosProfile::Liveliness::kAutomatic;
      p.liveliness_lease_ns = Finite(d);
    }
    dds_builtintopic_free_endpoint(endpoint);
    out.push_back(p);
  }
  return out;
}

std::uint64_t NowNs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

/// One recorded topic: its DDS reader and, from its first message on, its MCAP channel.
struct RecordedTopic {
  const recording::TfTopic* spec = nullptr;
  transport::Entity topic;
  transport::Entity reader;
  transport::Entity condition;
  std::uint16_t channel = 0;  // 0 until the first message
  std::uint32_t sequence = 0;
  std::uint64_t messages = 0;
};

}  // namespace

CLI::App* RecordCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "record",
      "Record the transform topics (rt/tf, rt/tf_static, framegraph/tf, framegraph/tf_static) into an MCAP file "
      "that Foxglove and rosbag2 open (profile ros2, cdr messages, chunked and indexed).");
  app->add_option("-o,--output", output_, "The .mcap file to write")->required();
  app->add_option("--duration", duration_s_, "Stop after S seconds (0 = until Ctrl-C)")->check(CLI::NonNegativeNumber);
  app->add_flag("--overwrite", overwrite_, "Replace the output file if it exists");
  app->add_flag("--ros-only", ros_only_, "Record only rt/tf and rt/tf_static (a strictly ROS 2 file)");
  app->add_option("--chunk-size", chunk_mb_, "MB of messages per chunk (a chunk is also closed after 5 s)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1024.0));
  flags_.Add(app, "Unused by record (it records whatever arrives)");
  app->footer(
      "Progress (messages, MB, elapsed time) is shown on a terminal only. Ctrl-C or SIGTERM ends the recording "
      "cleanly (the file is finished and indexed).\n"
      "Example:\n"
      "  framegraph record --domain 0 -o run1.mcap --duration 60\n"
      "Exit status: 0 when recorded, 1 on a DDS or file error, 2 on usage errors.");
  return app;
}

int RecordCommand::Run() {
  InstallStopHandler();
  core::Result<std::unique_ptr<recording::OutputSink>> sink = recording::OpenFileSink(output_, overwrite_);
  if (!sink) {
    std::cerr << "framegraph record: " << sink.error().message << '\n';
    return 1;
  }
  recording::McapWriterOptions options;
  options.library = "framegraph record";
  options.chunk_size = static_cast<std::size_t>(std::llround(chunk_mb_ * 1e6));
  core::Result<std::unique_ptr<recording::McapWriter>> created =
      recording::McapWriter::Create(std::move(*sink), options);
  if (!created) {
    std::cerr << "framegraph record: " << output_ << ": " << created.error().message << '\n';
    return 1;
  }
  recording::McapWriter& writer = **created;
  writer.AddMetadata(recording::kFramegraphMetadataName,
                     {{recording::kLatchedRepeatsKey,
                       "tf_static messages are repeated at the start of every chunk with their original sequence "
                       "and publish_time; skip a (channel, sequence) already seen"},
                      {"recorder", "framegraph record"},
                      {"domain", std::to_string(flags_.domain)}});
  const std::uint16_t ros_schema = writer.AddSchema(recording::kTfMessageSchemaName, recording::kTfMessageSchemaEncoding,
                                                    std::string(recording::TfMessageDefinition()));
  const std::uint16_t fg_schema =
      writer.AddSchema(recording::kTransformBatchSchemaName, recording::kTransformBatchSchemaEncoding,
                       std::string(recording::FramegraphIdl()));

  std::string failure;
  std::string per_topic;  // "/tf 1200, /tf_static 2, ..."
  std::uint64_t total = 0;
  try {
    transport::Participant participant(static_cast<dds_domainid_t>(flags_.domain), flags_.cyclone_config);
    transport::Entity waitset(dds_create_waitset(participant.get()), "dds_create_waitset");
    std::vector<RecordedTopic> topics;  // after the participant: its entities are deleted first
    topics.reserve(recording::kTfTopics.size());
    for (const recording::TfTopic& spec : recording::kTfTopics) {
      const bool ros = spec.schema == recording::TfSchema::kRosTfMessage;
      if (ros_only_ && !ros) continue;
      RecordedTopic t;
      t.spec = &spec;
      t.topic = transport::CreateTopic(participant.get(),
                                       ros ? &tf2_msgs_msg_dds__TFMessage__desc : &framegraph_wire_TransformBatch_desc,
                                       spec.dds_topic);
      transport::Qos qos;
      qos.Reliable().KeepLast(kReaderDepth);
      if (spec.is_static) {
        qos.TransientLocal(kReaderDepth);
      } else {
        qos.Volatile();
      }
      if (ros) qos.Xcdr1();
      t.reader = transport::Entity(dds_create_reader(participant.get(), t.topic.get(), qos.get(), nullptr),
                                   core::StrCat("dds_create_reader(", spec.dds_topic, ")"));
      t.condition = transport::Entity(dds_create_readcondition(t.reader.get(), DDS_ANY_STATE), "dds_create_readcondition");
      transport::CheckDds(dds_waitset_attach(waitset.get(), t.condition.get(), 0), "dds_waitset_attach");
      topics.push_back(std::move(t));
    }

    Progress progress("recording");
    std::vector<std::uint8_t> scratch;
    const auto start = std::chrono::steady_clock::now();
    const auto end = duration_s_ > 0 ? start + std::chrono::nanoseconds(static_cast<std::int64_t>(duration_s_ * 1e9))
                                     : std::chrono::steady_clock::time_point::max();
    auto drain = [&](RecordedTopic& t) {
      transport::TakeEachSerialized<64>(
          t.reader.get(), scratch, [&](std::span<const std::uint8_t> bytes, const dds_sample_info_t& info) {
            if (!failure.empty()) return;
            const std::uint64_t log_time = NowNs();
            if (t.channel == 0) {
              // The channel is made at its first message, when discovery knows the publishers'
              // QoS: rosbag2's offered_qos_profiles, which a replay follows.
              std::vector<QosProfile> offered = OfferedQos(t.reader.get());
              if (offered.empty()) offered.push_back(recording::DefaultTfQos(t.spec->is_static));
              const bool ros = t.spec->schema == recording::TfSchema::kRosTfMessage;
              t.channel = writer.AddChannel(ros ? ros_schema : fg_schema, t.spec->mcap_topic,
                                            recording::kMessageEncoding,
                                            {{recording::kOfferedQosKey, recording::ToOfferedQosYaml(offered)}});
            }
            const std::uint64_t publish_time =
                info.source_timestamp > 0 ? static_cast<std::uint64_t>(info.source_timestamp) : log_time;
            const core::Status written =
                t.spec->is_static
                    ? writer.WriteLatched(t.channel, info.publication_handle, ++t.sequence, log_time, publish_time, bytes)
                    : writer.Write(t.channel, ++t.sequence, log_time, publish_time, bytes);
            if (!written) {
              failure = written.error().message;
              return;
            }
            ++t.messages;
            ++total;
          });
    };
    while (!StopRequested() && failure.empty()) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= end) break;
      const auto wait = std::min<std::chrono::steady_clock::duration>(end - now, std::chrono::milliseconds(100));
      dds_waitset_wait(waitset.get(), nullptr, 0,
                       std::max<dds_duration_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count(), 0));
      for (RecordedTopic& t : topics) drain(t);
      // A quiet recording still reaches the disk: close a chunk that has been open too long.
      const std::optional<std::uint64_t> open = writer.open_chunk_start();
      if (failure.empty() && open && NowNs() > *open + options.chunk_duration_ns) {
        if (core::Status s = writer.CloseChunk(); !s) failure = s.error().message;
      }
      progress.Update(total, writer.bytes_written() + writer.bytes_buffered());
    }
    for (RecordedTopic& t : topics) drain(t);  // what arrived while stopping
    progress.Update(total, writer.bytes_written() + writer.bytes_buffered());
    progress.Finish();
    for (const RecordedTopic& t : topics) {
      per_topic += core::StrCat(per_topic.empty() ? "" : ", ", t.spec->mcap_topic, " ", std::to_string(t.messages));
    }
  } catch (const std::exception& e) {
    failure = e.what();
  }
  const core::Status closed = writer.Close();
  if (failure.empty() && !closed) failure = closed.error().message;
  if (!failure.empty()) {
    std::cerr << "framegraph record: " << output_ << ": " << failure << '\n';
    return 1;
  }
  std::cerr << "framegraph record: " << output_ << ": " << total << " messages (" << per_topic << ") in "
            << writer.chunk_count() << " chunks, " << Fixed(static_cast<double>(writer.bytes_written()) / 1e6, 3)
            << " MB\n";
  return 0;
}

}  // namespace framegraph::cli
