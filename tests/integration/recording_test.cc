// Integration tests of record and replay: real `framegraph record`/`replay` and framegraphd
// processes on a claimed domain, ROS 2-layout publishers (rt/tf, rt/tf_static, exactly as
// rmw_cyclonedds lays them out), and, where Node.js and npm are available, Foxglove's own MCAP
// readers checking the file.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph.h"
#include "framegraph/client/client.h"
#include "framegraph/core/str_cat.h"
#include "framegraph/recording/cdr.h"
#include "framegraph/recording/mapped_file.h"
#include "framegraph/recording/mcap_reader.h"
#include "framegraph/recording/mcap_writer.h"
#include "framegraph/recording/recording_loader.h"
#include "framegraph/recording/tf_channels.h"
#include "framegraph/testing/ros_tf_sample.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/transport/domain.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"
#include "ros2_tf.h"
#include "framegraph/testing/server_process.h"

extern char** environ;

namespace framegraph {
namespace {

using client::Client;
using client::ClientOptions;

using namespace std::chrono_literals;
using recording::RosTfMessage;
using recording::RosTransformStamped;
using testing::ServerProcess;
using testing::TestDomain;

// The codec against Cyclone itself: a sample written through the typed writer, taken raw
// (TakeEachSerialized, as the recorder takes it), is byte for byte what EncodeRosTfMessage /
// EncodeWireTransformBatch produce, and decodes to the values written.
TEST(RecordingTest, CdrCodecMatchesCycloneForBothTypes) {
  transport::Participant p(static_cast<dds_domainid_t>(TestDomain()));
  std::vector<core::SetRequest> sets(2);
  sets[0].parent = "map";
  sets[0].child = "odom";
  sets[0].stamp = core::FromNanoseconds(1'700'000'000'123'456'789);
  sets[0].p_PoCo_P = {1.5, -2, 3.25};
  sets[0].q_PC = {0.5, 0.5, -0.5, 0.5};
  sets[1].parent = "odom";
  sets[1].child = "a_rather_long_child_frame_name";
  sets[1].stamp = core::FromNanoseconds(-1'700'000'000);
  sets[1].p_PoCo_P = {0, 0, 1e-300};
  for (const bool ros : {true, false}) {
    SCOPED_TRACE(ros ? "TFMessage" : "TransformBatch");
    transport::Entity topic = transport::CreateTopic(
        p.get(), ros ? &tf2_msgs_msg_dds__TFMessage__desc : &framegraph_wire_TransformBatch_desc,
        ros ? "rt/tf" : "framegraph/tf");
    transport::Qos qos = ros ? transport::RosTfWriterQos() : transport::TfWriterQos();
    transport::Entity writer(dds_create_writer(p.get(), topic.get(), qos.get(), nullptr), "dds_create_writer");
    transport::Entity reader(dds_create_reader(p.get(), topic.get(), qos.get(), nullptr), "dds_create_reader");
    if (ros) {
      const transport::RosTfMessage sample(sets);
      ASSERT_GE(dds_write(writer.get(), &sample.get()), 0);
    } else {
      const transport::WireTransformBatch sample("the authority", sets);
      ASSERT_GE(dds_write(writer.get(), &sample.get()), 0);
    }
    std::vector<std::uint8_t> scratch, taken;
    for (int i = 0; i < 200 && taken.empty(); ++i) {
      transport::TakeEachSerialized(reader.get(), scratch, [&](std::span<const std::uint8_t> bytes, const dds_sample_info_t&) {
        taken.assign(bytes.begin(), bytes.end());
      });
      if (taken.empty()) std::this_thread::sleep_for(10ms);
    }
    ASSERT_FALSE(taken.empty()) << "no sample came back";
    core::Result<std::vector<core::SetRequest>> decoded = recording::DecodeTransforms(
        ros ? recording::TfSchema::kRosTfMessage : recording::TfSchema::kWireTransformBatch, taken, false, "t");
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    ASSERT_EQ(decoded->size(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
      EXPECT_EQ((*decoded)[k].parent, sets[k].parent);
      EXPECT_EQ((*decoded)[k].child, sets[k].child);
      EXPECT_EQ((*decoded)[k].stamp, sets[k].stamp);
      EXPECT_EQ((*decoded)[k].p_PoCo_P, sets[k].p_PoCo_P);
      EXPECT_EQ((*decoded)[k].q_PC, sets[k].q_PC);
    }
    if (ros) {
      recording::RosTfMessage m;
      for (const core::SetRequest& s : sets) {
        const std::int64_t ns = core::ToNanoseconds(s.stamp);
        const std::int64_t sec = ns >= 0 ? ns / 1'000'000'000 : -((-ns + 999'999'999) / 1'000'000'000);
        m.transforms.push_back({{static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(ns - sec * 1'000'000'000)},
                                s.parent, s.child, s.p_PoCo_P.x(), s.p_PoCo_P.y(), s.p_PoCo_P.z(), s.q_PC.x, s.q_PC.y,
                                s.q_PC.z, s.q_PC.w});
      }
      EXPECT_EQ(taken, recording::EncodeRosTfMessage(m));
    } else {
      core::Result<recording::WireTransformBatch> batch = recording::DecodeWireTransformBatch(taken);
      ASSERT_TRUE(batch.ok());
      EXPECT_EQ(batch->authority, "the authority");
      EXPECT_EQ(taken, recording::EncodeWireTransformBatch(*batch));
    }
  }
}

/// A child process (the CLI), started with posix_spawn; SIGKILLed if still running at the end.
class Process {
 public:
  explicit Process(std::vector<std::string> args) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
  }
  ~Process() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  void Signal(int signal) const {
    if (pid_ > 0) kill(pid_, signal);
  }
  /// The exit status, or -1 when it did not exit within `timeout` (then it is killed).
  int Wait(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return -1;
    int status = 0;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) return -1;
      std::this_thread::sleep_for(10ms);
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t pid_ = -1;
};

std::string TempDir() {
  char pattern[] = "/tmp/framegraph-recording-test.XXXXXX";
  const char* dir = mkdtemp(pattern);
  return dir != nullptr ? dir : "/tmp";
}

/// Waits (bounded) until `writer` has matched at least one reader.
bool WaitMatched(dds_entity_t writer, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    dds_publication_matched_status_t s{};
    if (dds_get_publication_matched_status(writer, &s) == DDS_RETCODE_OK && s.current_count > 0) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

/// What the ROS 2-layout publisher sent: per topic, every message, with its source timestamp.
struct Published {
  std::vector<RosTfMessage> tf;
  std::vector<dds_time_t> tf_times;
  std::vector<RosTfMessage> tf_static;
  std::vector<dds_time_t> tf_static_times;
};

RosTransformStamped Transform(const char* parent, const char* child, std::int32_t sec, std::uint32_t nanosec, double x,
                              double y, double yaw) {
  RosTransformStamped t;
  t.stamp = {sec, nanosec};
  t.frame_id = parent;
  t.child_frame_id = child;
  t.tx = x;
  t.ty = y;
  t.tz = 0.125;
  t.qz = std::sin(yaw / 2);
  t.qw = std::cos(yaw / 2);
  return t;
}

/// Runs `framegraph record` on `domain` while a ROS 2-layout publisher (rt/tf_static once, rt/tf
/// 60 times at ~100 Hz, two transforms each) writes with explicit source timestamps; returns what
/// it published. The recorder is stopped with SIGINT, which must finish the file.
Published RecordRosPublisher(int domain, const std::string& file) {
  Published out;
  Process recorder({FRAMEGRAPH_CLI_PATH, "record", "--domain", std::to_string(domain), "-o", file, "--duration", "30"});
  transport::Participant ros(static_cast<dds_domainid_t>(domain));
  transport::Entity tf_topic = transport::CreateTopic(ros.get(), &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf");
  transport::Entity static_topic = transport::CreateTopic(ros.get(), &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf_static");
  transport::Entity tf_writer(dds_create_writer(ros.get(), tf_topic.get(), transport::RosTfWriterQos().get(), nullptr),
                              "dds_create_writer");
  transport::Entity static_writer(
      dds_create_writer(ros.get(), static_topic.get(), transport::RosTfStaticWriterQos().get(), nullptr),
      "dds_create_writer");
  EXPECT_TRUE(WaitMatched(tf_writer.get(), 15s)) << "the recorder's rt/tf reader never matched";
  EXPECT_TRUE(WaitMatched(static_writer.get(), 15s)) << "the recorder's rt/tf_static reader never matched";

  RosTfMessage statics;
  statics.transforms.push_back(Transform("base_link", "laser", 0, 0, 0.2, 0, 0));
  statics.transforms.push_back(Transform("base_link", "camera", 0, 0, 0.25, -0.05, 0.1));
  const dds_time_t static_time = 1'700'000'000'123'456'789;  // a source timestamp of our choosing
  EXPECT_GE(dds_write_ts(static_writer.get(), testing::RosTfSample(statics).get(), static_time), 0);
  out.tf_static.push_back(statics);
  out.tf_static_times.push_back(static_time);
  for (int i = 0; i < 60; ++i) {
    RosTfMessage m;
    const auto sec = static_cast<std::int32_t>(1'700'000'100 + i / 100);
    const auto nanosec = static_cast<std::uint32_t>((i % 100) * 10'000'000);
    m.transforms.push_back(Transform("map", "odom", sec, nanosec, 1.5, -2.5, 0.01 * i));
    m.transforms.push_back(Transform("odom", "base_link", sec, nanosec, 0.1 * i, 0.05 * i, -0.02 * i));
    const dds_time_t ts = 1'700'000'100'000'000'000 + i * 10'000'000 + 777;
    EXPECT_GE(dds_write_ts(tf_writer.get(), testing::RosTfSample(m).get(), ts), 0);
    out.tf.push_back(m);
    out.tf_times.push_back(ts);
    std::this_thread::sleep_for(10ms);
  }
  std::this_thread::sleep_for(500ms);  // reliable delivery of the last samples
  recorder.Signal(SIGINT);
  EXPECT_EQ(recorder.Wait(20s), 0) << "framegraph record did not finish cleanly on SIGINT";
  return out;
}

struct RecordedMessage {
  std::string topic;
  recording::mcap::MessageView view;
};

TEST(RecordingTest, RecordsARos2LayoutPublisherExactly) {
  const std::string dir = TempDir();
  const std::string file = dir + "/ros.mcap";
  const auto before = std::chrono::system_clock::now();
  const Published published = RecordRosPublisher(TestDomain(), file);
  const auto after = std::chrono::system_clock::now();

  core::Result<recording::MappedFile> mapped = recording::MappedFile::Open(file);
  ASSERT_TRUE(mapped.ok()) << mapped.error().message;
  core::Result<recording::McapReader> reader = recording::McapReader::Open(mapped->bytes());
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader->header().profile, "ros2");
  std::map<std::string, recording::mcap::Channel> channels;
  for (const auto& [id, c] : reader->summary().channels) channels[c.topic] = c;
  ASSERT_EQ(channels.count("/tf"), 1u);
  ASSERT_EQ(channels.count("/tf_static"), 1u);
  for (const char* topic : {"/tf", "/tf_static"}) {
    const recording::mcap::Channel& c = channels[topic];
    EXPECT_EQ(c.message_encoding, "cdr");
    const recording::mcap::Schema& s = reader->summary().schemas.at(c.schema_id);
    EXPECT_EQ(s.name, "tf2_msgs/msg/TFMessage");
    EXPECT_EQ(s.encoding, "ros2msg");
    EXPECT_EQ(s.data, recording::TfMessageDefinition());
  }
  // offered_qos_profiles: what the publisher offered, from discovery (rmw's numbers).
  core::Result<std::vector<recording::QosProfile>> tf_qos =
      recording::ParseOfferedQosYaml(channels["/tf"].metadata.at("offered_qos_profiles"));
  core::Result<std::vector<recording::QosProfile>> static_qos =
      recording::ParseOfferedQosYaml(channels["/tf_static"].metadata.at("offered_qos_profiles"));
  ASSERT_TRUE(tf_qos.ok() && static_qos.ok());
  ASSERT_EQ(tf_qos->size(), 1u);
  ASSERT_EQ(static_qos->size(), 1u);
  EXPECT_EQ((*tf_qos)[0], recording::DefaultTfQos(false));   // KEEP_LAST 100, RELIABLE, VOLATILE
  EXPECT_EQ((*static_qos)[0], recording::DefaultTfQos(true));  // KEEP_LAST 1, RELIABLE, TRANSIENT_LOCAL

  // Every message: the exact bytes Cyclone received (the 4-byte encapsulation header included,
  // which our encoder reproduces byte for byte), the source timestamp as publish time, and a log
  // time taken on receipt.
  std::map<std::uint16_t, std::string> topic_of;
  for (const auto& [id, c] : reader->summary().channels) topic_of[id] = c.topic;
  std::vector<std::vector<std::uint8_t>> tf_bytes, static_bytes;
  std::vector<std::uint64_t> tf_publish, static_publish;
  std::uint32_t last_static_sequence = 0;
  const auto ns = [](std::chrono::system_clock::time_point t) {
    return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
  };
  recording::McapReader::Visitor v;
  v.on_message = [&](const recording::mcap::MessageView& m) {
    EXPECT_GE(m.log_time, ns(before));
    EXPECT_LE(m.log_time, ns(after));
    const std::string& topic = topic_of[m.channel_id];
    if (topic == "/tf") {
      tf_bytes.emplace_back(m.data.begin(), m.data.end());
      tf_publish.push_back(m.publish_time);
    } else if (topic == "/tf_static" && m.sequence != last_static_sequence) {
      last_static_sequence = m.sequence;  // repeats in later chunks carry the same sequence
      static_bytes.emplace_back(m.data.begin(), m.data.end());
      static_publish.push_back(m.publish_time);
    }
    return core::Status(core::Ok{});
  };
  const core::Status read = reader->ReadAll(v);
  ASSERT_TRUE(read.ok()) << read.error().message;
  ASSERT_EQ(tf_bytes.size(), published.tf.size());
  ASSERT_EQ(static_bytes.size(), 1u);
  for (std::size_t i = 0; i < tf_bytes.size(); ++i) {
    EXPECT_EQ(tf_bytes[i], recording::EncodeRosTfMessage(published.tf[i])) << "message " << i;
    core::Result<RosTfMessage> decoded = recording::DecodeRosTfMessage(tf_bytes[i]);
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    EXPECT_EQ(*decoded, published.tf[i]) << "message " << i;
    EXPECT_EQ(tf_publish[i], static_cast<std::uint64_t>(published.tf_times[i]));
  }
  EXPECT_EQ(static_bytes[0], recording::EncodeRosTfMessage(published.tf_static[0]));
  EXPECT_EQ(static_publish[0], static_cast<std::uint64_t>(published.tf_static_times[0]));

  // And the loader answers from it.
  core::Result<recording::LoadedRecording> loaded = recording::LoadRecording(mapped->bytes());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->report.transforms, 2u * 60u + 2u);
  core::Result<core::StampedTransform> X = loaded->graph->Lookup("odom", "laser", core::FromSeconds(1'700'000'100.3));
  ASSERT_TRUE(X.ok()) << X.error().message;
  EXPECT_NEAR(X->X_target_source.translation().x(), 0.1 * 30 + 0.2 * std::cos(-0.6), 1e-9);
  std::filesystem::remove_all(dir);
}

/// A whole text file ("" if it cannot be read). (Not istreambuf_iterator: g++ 12 reports a
/// -Wnull-dereference false positive inside it.)
std::string ReadText(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return {};
  std::string text;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) text.append(buffer, n);
  std::fclose(f);
  return text;
}

/// `cmd` through /bin/sh; its exit status.
int Shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string ExpectedJson(const std::vector<RosTfMessage>& messages) {
  std::string out = "[";
  char number[64];
  auto d = [&](double v) {
    std::snprintf(number, sizeof number, "%.17g", v);
    return std::string(number);
  };
  for (std::size_t i = 0; i < messages.size(); ++i) {
    out += i == 0 ? "[" : ",[";
    for (std::size_t k = 0; k < messages[i].transforms.size(); ++k) {
      const RosTransformStamped& t = messages[i].transforms[k];
      out += core::StrCat(k == 0 ? "" : ",", "{\"parent\":\"", t.frame_id, "\",\"child\":\"", t.child_frame_id,
                          "\",\"sec\":", std::to_string(t.stamp.sec), ",\"nanosec\":", std::to_string(t.stamp.nanosec),
                          ",\"t\":[", d(t.tx), ",", d(t.ty), ",", d(t.tz), "],\"q\":[", d(t.qx), ",", d(t.qy), ",",
                          d(t.qz), ",", d(t.qw), "]}");
    }
    out += "]";
  }
  return out + "]";
}

TEST(RecordingTest, FoxgloveReadersDecodeTheRecording) {
  if (Shell("command -v node >/dev/null && command -v npm >/dev/null") != 0) {
    GTEST_SKIP() << "Node.js or npm is not installed: the Foxglove reader check needs both";
  }
  const std::string dir = TempDir();
  // Foxglove's readers, installed for this test only (the product never depends on them).
  const std::string install = core::StrCat("cd ", dir, " && timeout 180 npm install --no-audit --no-fund --loglevel=error "
                                           "--no-save @mcap/core @foxglove/rosmsg @foxglove/rosmsg2-serialization "
                                           ">npm.log 2>&1");
  if (Shell(install) != 0) {
    const std::string text = ReadText(dir + "/npm.log");
    std::filesystem::remove_all(dir);
    GTEST_SKIP() << "npm could not install @mcap/core and @foxglove/rosmsg2-serialization (no registry?): " << text;
  }
  const std::string file = dir + "/ros.mcap";
  const Published published = RecordRosPublisher(TestDomain(), file);
  {
    std::ofstream expected(dir + "/expected.json");
    expected << "{\"/tf\":" << ExpectedJson(published.tf) << ",\"/tf_static\":" << ExpectedJson(published.tf_static)
             << "}\n";
  }
  std::filesystem::copy_file(FRAMEGRAPH_FOXGLOVE_CHECK, dir + "/foxglove_check.cjs");
  const int rc = Shell(core::StrCat("cd ", dir, " && node foxglove_check.cjs ros.mcap expected.json >check.log 2>&1"));
  const std::string text = ReadText(dir + "/check.log");
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("foxglove: ok: profile ros2, /tf 60, /tf_static 1"), std::string::npos) << text;
  std::cout << text;
  std::filesystem::remove_all(dir);
}

// ---- replay ----------------------------------------------------------------------------------

// Frames: M map, O odom, B base_link, L laser.
constexpr std::int64_t kT0 = 1'700'000'000;  // seconds

/// A recording as `framegraph record` writes it: base_link->laser static on /tf_static,
/// odom->base_link at 20 Hz on /tf for `seconds` (x = t - t0), map->odom on framegraph/tf_static.
std::string WriteRobotRecording(const std::string& path, int seconds) {
  auto sink = recording::OpenFileSink(path, true);
  EXPECT_TRUE(sink.ok());
  recording::McapWriterOptions options;
  options.chunk_size = 4096;
  auto created = recording::McapWriter::Create(std::move(*sink), options);
  recording::McapWriter& w = **created;
  w.AddMetadata(recording::kFramegraphMetadataName, {{recording::kLatchedRepeatsKey, "yes"}});
  const std::uint16_t ros = w.AddSchema(recording::kTfMessageSchemaName, recording::kTfMessageSchemaEncoding,
                                        std::string(recording::TfMessageDefinition()));
  const std::uint16_t fg = w.AddSchema(recording::kTransformBatchSchemaName, recording::kTransformBatchSchemaEncoding,
                                       std::string(recording::FramegraphIdl()));
  const recording::QosProfile dyn = recording::DefaultTfQos(false), st = recording::DefaultTfQos(true);
  const std::uint16_t tf = w.AddChannel(ros, "/tf", "cdr", {{"offered_qos_profiles", recording::ToOfferedQosYaml({&dyn, 1})}});
  const std::uint16_t tf_static =
      w.AddChannel(ros, "/tf_static", "cdr", {{"offered_qos_profiles", recording::ToOfferedQosYaml({&st, 1})}});
  const std::uint16_t fg_static =
      w.AddChannel(fg, "framegraph/tf_static", "cdr", {{"offered_qos_profiles", recording::ToOfferedQosYaml({&st, 1})}});
  const std::uint64_t log0 = static_cast<std::uint64_t>(kT0) * 1'000'000'000;
  RosTfMessage laser;
  laser.transforms.push_back(Transform("base_link", "laser", 0, 0, 0.2, 0, 0));
  EXPECT_TRUE(w.WriteLatched(tf_static, 1, 1, log0, log0, recording::EncodeRosTfMessage(laser)).ok());
  recording::WireTransformBatch map_odom;
  map_odom.authority = "localizer";
  map_odom.transforms.push_back({{0, 0}, "map", "odom", 10, 0, 0, 1, 0, 0, 0});
  EXPECT_TRUE(w.WriteLatched(fg_static, 2, 1, log0, log0, recording::EncodeWireTransformBatch(map_odom)).ok());
  for (int i = 0; i <= seconds * 20; ++i) {
    const std::uint64_t t = log0 + static_cast<std::uint64_t>(i) * 50'000'000;
    RosTfMessage m;
    m.transforms.push_back(Transform("odom", "base_link", static_cast<std::int32_t>(kT0 + i / 20),
                                     static_cast<std::uint32_t>((i % 20) * 50'000'000), i / 20.0, 0, 0));
    EXPECT_TRUE(w.Write(tf, static_cast<std::uint32_t>(i + 1), t, t, recording::EncodeRosTfMessage(m)).ok());
  }
  EXPECT_TRUE(w.Close().ok());
  return path;
}

ClientOptions Options(int domain) {
  ClientOptions o;
  o.domain_id = domain;
  return o;
}

TEST(ReplayTest, ARunningServerGetsTheFramesAndLookupMcapAgrees) {
  const std::string dir = TempDir();
  const std::string file = WriteRobotRecording(dir + "/robot.mcap", 2);
  const int domain = TestDomain();
  ServerProcess server(domain);
  Client client(Options(domain));
  ASSERT_TRUE(client.WaitForServer(10s));
  Process replay({FRAMEGRAPH_CLI_PATH, "replay", file, "--domain", std::to_string(domain)});
  // The statics arrive first; the dynamics at the recorded pace (2 s of them).
  const core::TimePoint t = core::FromNanoseconds(kT0 * 1'000'000'000 + 1'525'000'000);
  Client::StampedResult live = client.WaitForTransform("map", "laser", t, 15s);
  ASSERT_TRUE(live.ok()) << live.error().message;
  EXPECT_NEAR(live->X_target_source.translation().x(), 10 + 1.525 + 0.2, 1e-9);
  EXPECT_EQ(replay.Wait(20s), 0);

  // The same lookup from the file, offline.
  core::Result<recording::LoadedRecording> loaded = recording::LoadRecordingFile(file);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  core::Result<core::StampedTransform> offline = loaded->graph->Lookup("map", "laser", t);
  ASSERT_TRUE(offline.ok()) << offline.error().message;
  EXPECT_EQ(offline->stamp, live->stamp);
  EXPECT_TRUE(offline->X_target_source.translation().isApprox(live->X_target_source.translation(), 1e-12));
  EXPECT_TRUE(offline->X_target_source.rotation().quaternion().isApprox(live->X_target_source.rotation().quaternion(),
                                                                         1e-12));
  // Every recorded dynamic sample reached the server (it keeps 10 s, the recording is 2 s).
  core::Result<std::vector<core::FrameInfo>> frames = client.ListFrames(5s);
  ASSERT_TRUE(frames.ok());
  for (const core::FrameInfo& f : *frames) {
    if (f.name == "base_link") {
      EXPECT_EQ(f.sample_count, 41u);
    }
    if (f.name == "odom") {
      EXPECT_TRUE(f.is_static);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(ReplayTest, AServerThatJoinsLateStillGetsTheStatics) {
  const std::string dir = TempDir();
  const std::string file = WriteRobotRecording(dir + "/robot.mcap", 6);
  const int domain = TestDomain();
  Process replay({FRAMEGRAPH_CLI_PATH, "replay", file, "--domain", std::to_string(domain), "--timeout", "0"});
  std::this_thread::sleep_for(1500ms);  // the statics went out long before the server exists
  ServerProcess server(domain);
  Client client(Options(domain));
  ASSERT_TRUE(client.WaitForServer(10s));
  // TRANSIENT_LOCAL: both static topics (rt/tf_static and framegraph/tf_static) reach it.
  Client::StampedResult statics = client.WaitForTransform("map", "odom", core::kTimeZero, 10s);
  ASSERT_TRUE(statics.ok()) << statics.error().message;
  EXPECT_NEAR(statics->X_target_source.translation().x(), 10, 1e-12);
  Client::StampedResult laser = client.WaitForTransform("base_link", "laser", core::kTimeZero, 10s);
  ASSERT_TRUE(laser.ok()) << laser.error().message;
  // ...and the dynamics from the moment it joined.
  Client::StampedResult moving = client.WaitForTransform("map", "laser", core::kTimeZero, 10s);
  ASSERT_TRUE(moving.ok()) << moving.error().message;
  EXPECT_GT(moving->stamp, core::FromSeconds(static_cast<double>(kT0) + 1.0));
  replay.Signal(SIGINT);
  EXPECT_EQ(replay.Wait(10s), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace framegraph
