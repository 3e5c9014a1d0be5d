// framegraph-record-bench: what `framegraph record` keeps up with, and what the recording library
// costs offline. Prints figures; asserts nothing (timing on a shared machine is not a test).
//
//   framegraph-record-bench --domain N [--rate HZ] [--seconds S] [--transforms K] [--keep-all]
//
// Live: spawns `framegraph record`, publishes ROS 2-layout TFMessages (K transforms each) on
// rt/tf at HZ (0 = as fast as dds_write goes) for S seconds, stops the recorder with SIGINT and
// compares what the file holds with what was sent; the recorder's CPU time comes from wait4.
// Offline: McapWriter into memory, McapReader::ReadAll (CRCs checked) and LoadRecording over
// the same bytes, in messages per second.
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "framegraph/recording/cdr.h"
#include "framegraph/recording/mapped_file.h"
#include "framegraph/recording/mcap_reader.h"
#include "framegraph/recording/mcap_writer.h"
#include "framegraph/recording/recording_loader.h"
#include "framegraph/recording/tf_channels.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/topics.h"
#include "framegraph/testing/ros_tf_sample.h"
#include "ros2_tf.h"

extern char** environ;

namespace {

using namespace framegraph;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

recording::RosTfMessage Message(int k, std::uint64_t i) {
  recording::RosTfMessage m;
  for (int j = 0; j < k; ++j) {
    recording::RosTransformStamped t;
    t.stamp = {static_cast<std::int32_t>(1'700'000'000 + i / 1000), static_cast<std::uint32_t>((i % 1000) * 1'000'000)};
    t.frame_id = j == 0 ? "odom" : "base_link";
    t.child_frame_id = "link_" + std::to_string(j);
    t.tx = static_cast<double>(i) * 1e-3;
    t.qw = 1;
    m.transforms.push_back(t);
  }
  return m;
}

int Live(int domain, double rate, double seconds, int k, bool keep_all) {
  char dir_pattern[] = "/tmp/framegraph-record-bench.XXXXXX";
  const std::string dir = mkdtemp(dir_pattern);
  const std::string file = dir + "/bench.mcap";
  std::vector<std::string> args = {FRAMEGRAPH_CLI_PATH, "record", "--domain", std::to_string(domain), "-o", file,
                                   "--ros-only"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return 1;

  transport::Participant participant(static_cast<dds_domainid_t>(domain));
  transport::Entity topic = transport::CreateTopic(participant.get(), &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf");
  // tf2_ros's KEEP_LAST 100 by default; --keep-all makes the writer wait for the recorder instead
  // of overwriting what it has not acknowledged (to tell the recorder's losses from the writer's).
  transport::Qos qos = transport::RosTfWriterQos();
  if (keep_all) qos.KeepAll();
  transport::Entity writer(dds_create_writer(participant.get(), topic.get(), qos.get(), nullptr), "dds_create_writer");
  for (int i = 0; i < 1000; ++i) {
    dds_publication_matched_status_t s{};
    dds_get_publication_matched_status(writer.get(), &s);
    if (s.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // Pre-built samples (the publisher's own cost is not what is measured).
  std::vector<recording::RosTfMessage> messages;
  for (int i = 0; i < 1000; ++i) messages.push_back(Message(k, static_cast<std::uint64_t>(i)));
  std::vector<testing::RosTfSample> samples;
  samples.reserve(messages.size());
  for (const auto& m : messages) samples.emplace_back(m);
  const std::size_t sample_bytes = recording::EncodeRosTfMessage(messages[0]).size();
  std::uint64_t sent = 0, failed = 0;
  const auto start = Clock::now();
  const auto end = start + std::chrono::nanoseconds(static_cast<std::int64_t>(seconds * 1e9));
  auto next = start;
  const auto period = rate > 0 ? std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate)) : std::chrono::nanoseconds(0);
  while (Clock::now() < end) {
    if (dds_write(writer.get(), samples[(sent + failed) % samples.size()].get()) >= 0) {
      ++sent;
    } else {
      ++failed;
    }
    if (rate > 0) {
      next += period;
      std::this_thread::sleep_until(next);
    }
  }
  const double publish_s = Seconds(Clock::now() - start);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the last samples arrive
  kill(pid, SIGINT);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  const double cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;

  core::Result<recording::MappedFile> mapped = recording::MappedFile::Open(file);
  if (!mapped) {
    std::fprintf(stderr, "%s\n", mapped.error().message.c_str());
    return 1;
  }
  core::Result<recording::McapReader> reader = recording::McapReader::Open(mapped->bytes());
  if (!reader) {
    std::fprintf(stderr, "%s\n", reader.error().message.c_str());
    return 1;
  }
  const std::uint64_t recorded = reader->summary().statistics ? reader->summary().statistics->message_count : 0;
  // Which messages are missing: the payloads carry their index in translation.x (i * 1e-3).
  std::uint64_t expected_index = 0, gaps = 0, first_gap = 0;
  recording::McapReader::Visitor visitor;
  visitor.on_message = [&](const recording::mcap::MessageView& m) {
    core::Result<recording::RosTfMessage> decoded = recording::DecodeRosTfMessage(m.data);
    if (decoded && !decoded->transforms.empty()) {
      const auto index = static_cast<std::uint64_t>(std::llround(decoded->transforms[0].tx * 1e3));
      if (index != expected_index % 1000) {
        if (gaps++ == 0) first_gap = expected_index;
        expected_index = index;  // resynchronise (within the 1000-sample cycle)
      }
      ++expected_index;
    }
    return core::Status(core::Ok{});
  };
  (void)reader->ReadAll(visitor);
  const double mb = static_cast<double>(mapped->bytes().size()) / 1e6;
  std::printf(
      "live: target %s, %s writer, %d transform(s) per message (%zu B CDR): sent %llu in %.2f s (%.0f msg/s, %llu write "
      "errors), recorded %llu (%.3f%% missing); file %.2f MB = %.1f B/msg, %.2f MB/s; recorder CPU %.2f s = %.1f%% "
      "of one core over its %.2f s; %llu gap(s) in the sequence, the first at message %llu\n",
      rate > 0 ? (std::to_string(static_cast<int>(rate)) + " Hz").c_str() : "as fast as possible",
      keep_all ? "KEEP_ALL" : "KEEP_LAST 100", k, sample_bytes,
      static_cast<unsigned long long>(sent), publish_s, static_cast<double>(sent) / publish_s,
      static_cast<unsigned long long>(failed), static_cast<unsigned long long>(recorded),
      sent > 0 ? 100.0 * (static_cast<double>(sent) - static_cast<double>(recorded)) / static_cast<double>(sent) : 0.0, mb,
      recorded > 0 ? static_cast<double>(mapped->bytes().size()) / static_cast<double>(recorded) : 0.0, mb / publish_s, cpu_s,
      100.0 * cpu_s / (publish_s + 1.0), publish_s + 1.0, static_cast<unsigned long long>(gaps),
      static_cast<unsigned long long>(first_gap));
  std::remove(file.c_str());
  rmdir(dir.c_str());
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : 1;
}

void Offline(int k) {
  constexpr std::uint64_t kMessages = 200'000;
  std::vector<std::vector<std::uint8_t>> payloads;
  for (int i = 0; i < 1000; ++i) payloads.push_back(recording::EncodeRosTfMessage(Message(k, static_cast<std::uint64_t>(i))));
  std::vector<std::uint8_t> bytes;
  bytes.reserve(kMessages * (payloads[0].size() + 40));
  const auto t0 = Clock::now();
  {
    auto w = recording::McapWriter::Create(std::make_unique<recording::MemorySink>(bytes));
    const std::uint16_t s = (*w)->AddSchema(recording::kTfMessageSchemaName, recording::kTfMessageSchemaEncoding,
                                            std::string(recording::TfMessageDefinition()));
    const std::uint16_t c = (*w)->AddChannel(s, "/tf", "cdr", {});
    for (std::uint64_t i = 0; i < kMessages; ++i) {
      const std::uint64_t t = 1'700'000'000'000'000'000 + i * 1'000'000;
      (void)(*w)->Write(c, static_cast<std::uint32_t>(i), t, t, payloads[i % payloads.size()]);
    }
    (void)(*w)->Close();
  }
  const double write_s = Seconds(Clock::now() - t0);
  core::Result<recording::McapReader> reader = recording::McapReader::Open(bytes);
  std::uint64_t read = 0;
  const auto t1 = Clock::now();
  recording::McapReader::Visitor v;
  v.on_message = [&](const recording::mcap::MessageView&) {
    ++read;
    return core::Status(core::Ok{});
  };
  (void)reader->ReadAll(v);
  const double read_s = Seconds(Clock::now() - t1);
  const auto t2 = Clock::now();
  core::Result<recording::LoadedRecording> loaded = recording::LoadRecording(bytes);
  const double load_s = Seconds(Clock::now() - t2);
  const double mb = static_cast<double>(bytes.size()) / 1e6;
  std::printf(
      "offline: %llu messages of %zu B, %.1f MB: write %.2f M msg/s (%.0f MB/s), read with CRCs %.2f M msg/s (%.0f "
      "MB/s), load into a FrameGraph %.2f M transforms/s (2 passes)%s\n",
      static_cast<unsigned long long>(kMessages), payloads[0].size(), mb, static_cast<double>(kMessages) / write_s / 1e6, mb / write_s,
      static_cast<double>(read) / read_s / 1e6, mb / read_s,
      loaded ? static_cast<double>(loaded->report.transforms) / load_s / 1e6 : 0.0,
      loaded ? "" : (" (load failed: " + loaded.error().message + ")").c_str());
}

}  // namespace

int main(int argc, char** argv) {
  int domain = -1, k = 1;
  double rate = 1000, seconds = 10;
  bool offline_only = false, keep_all = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--domain") domain = std::atoi(value().c_str());
    else if (a == "--rate") rate = std::atof(value().c_str());
    else if (a == "--seconds") seconds = std::atof(value().c_str());
    else if (a == "--transforms") k = std::max(1, std::atoi(value().c_str()));
    else if (a == "--offline-only") offline_only = true;
    else if (a == "--keep-all") keep_all = true;
    else {
      std::fprintf(stderr, "usage: framegraph-record-bench --domain N [--rate HZ (0 = max)] [--seconds S] "
                           "[--transforms K] [--keep-all] [--offline-only]\n");
      return 2;
    }
  }
  Offline(k);
  if (offline_only) return 0;
  if (domain < 0) {
    std::fprintf(stderr, "framegraph-record-bench: --domain is required for the live part\n");
    return 2;
  }
  return Live(domain, rate, seconds, k, keep_all);
}
