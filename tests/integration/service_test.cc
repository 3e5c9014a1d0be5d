// Integration tests: real framegraphd processes on loopback, one DDS domain per test, claimed for it
// (framegraph/testing/test_domain.h) so that suites running side by side never share one,
// driven through framegraph::client::Client, raw transport endpoints and ROS 2-layout writers.
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <functional>
#include <future>
#include <mutex>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "framegraph/core/frame_graph.h"
#include "framegraph/core/requests.h"
#include "framegraph/transport/client_channel.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"
#include "ros2_tf.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/testing/server_process.h"
#include "framegraph/core/str_cat.h"

namespace framegraph {
namespace {

using namespace std::chrono_literals;
using client::Broadcaster;
using client::Client;
using client::ClientOptions;
using client::MakeSet;
using client::PoseUpdate;
using client::StaticBroadcaster;
using core::ErrorCode;
using core::RigidTransform;
using core::Rotation;
using testing::ServerProcess;
using testing::TestDomain;

constexpr auto kTimeout = 2s;

core::TimePoint Sec(double s) { return core::FromSeconds(s); }
RigidTransform Tr(double x, double y, double z, double yaw = 0) {
  return RigidTransform(*Rotation::FromRollPitchYaw(0, 0, yaw), Eigen::Vector3d(x, y, z));
}
ClientOptions Options(int domain) {
  ClientOptions o;
  o.domain_id = domain;
  return o;
}
std::string Msg(const core::Error& e) { return std::string(core::ToString(e.code)) + ": " + e.message; }

#define ASSERT_OK(r) ASSERT_TRUE((r).ok()) << Msg((r).error())

// ---------------------------------------------------------------------------------------------
TEST(ServiceTest, EveryRequestTypeAndErrorCode) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));

  // Frames: W world, B base, L laser, O other (a second tree).
  ASSERT_OK(client.Set("world", "base", Sec(1), Tr(1, 0, 0), false, kTimeout));
  ASSERT_OK(client.Set("world", "base", Sec(2), Tr(2, 0, 0), false, kTimeout));
  ASSERT_OK(client.Set("base", "laser", core::kTimeZero, Tr(0, 0, 0.5), true, kTimeout));
  ASSERT_OK(client.Set("other", "x", Sec(1), Tr(0, 0, 0), false, kTimeout));

  // lookup, interpolated and latest
  auto X_WL = client.Lookup("world", "laser", Sec(1.5), kTimeout);
  ASSERT_OK(X_WL);
  EXPECT_NEAR(X_WL->X_target_source.translation().x(), 1.5, 1e-12);
  EXPECT_NEAR(X_WL->X_target_source.translation().z(), 0.5, 1e-12);
  EXPECT_EQ(X_WL->stamp, Sec(1.5));
  auto latest = client.Lookup("world", "laser", core::kTimeZero, kTimeout);
  ASSERT_OK(latest);
  EXPECT_EQ(latest->stamp, Sec(2));
  EXPECT_NEAR(latest->X_target_source.translation().x(), 2, 1e-12);

  // time travel: laser at t=1 seen from laser at t=2, through world
  auto travel = client.Lookup("laser", Sec(2), "laser", Sec(1), "world", kTimeout);
  ASSERT_OK(travel);
  EXPECT_NEAR(travel->X_target_source.translation().x(), -1, 1e-12);

  // can_transform
  auto can = client.CanTransform("world", "laser", Sec(1.5), kTimeout);
  ASSERT_OK(can);
  EXPECT_TRUE(can->possible());
  auto cannot = client.CanTransform("world", "nowhere", core::kTimeZero, kTimeout);
  ASSERT_OK(cannot);
  EXPECT_FALSE(cannot->possible());
  EXPECT_EQ(cannot->reason->code, ErrorCode::kLookup);

  // transform point and pose
  auto p = client.TransformPoint("world", "laser", Sec(2), Eigen::Vector3d(1, 0, 0), kTimeout);
  ASSERT_OK(p);
  EXPECT_NEAR(p->x(), 3, 1e-12);
  EXPECT_NEAR(p->z(), 0.5, 1e-12);
  core::PoseInput pose_in;
  pose_in.position = {0, 1, 0};
  pose_in.orientation = {std::cos(std::numbers::pi / 4), 0, 0, std::sin(std::numbers::pi / 4)};
  auto pose = client.TransformPose("world", "laser", Sec(2), pose_in, kTimeout);
  ASSERT_OK(pose);
  EXPECT_NEAR(pose->position.y(), 1, 1e-12);
  EXPECT_NEAR(pose->orientation.quaternion().z(), std::sin(std::numbers::pi / 4), 1e-12);

  // convert
  core::ConvertRequest conv;
  conv.from = core::RpyRep{0, 0, 90, true};
  conv.to = core::RotationKind::kQuaternion;
  auto q = client.Convert(conv, kTimeout);
  ASSERT_OK(q);
  const auto& qr = std::get<core::QuaternionRep>(q->result).q;
  EXPECT_NEAR(qr.w, std::cos(std::numbers::pi / 4), 1e-12);
  EXPECT_NEAR(qr.z, std::sin(std::numbers::pi / 4), 1e-12);

  // frames, graph, stats
  auto frames = client.ListFrames(kTimeout);
  ASSERT_OK(frames);
  std::set<std::string> names;
  for (const auto& f : *frames) names.insert(f.name);
  EXPECT_TRUE(names.count("base") && names.count("laser") && names.count("x"));
  auto graph = client.Graph(kTimeout);
  ASSERT_OK(graph);
  EXPECT_NE(graph->find("\"world\" -> \"base\""), std::string::npos) << *graph;
  auto stats = client.Stats(kTimeout);
  ASSERT_OK(stats);
  EXPECT_GE(stats->frames, 3u);
  EXPECT_GE(stats->requests_total, 10u);

  // error codes
  auto unknown = client.Lookup("world", "nowhere", core::kTimeZero, kTimeout);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().code, ErrorCode::kLookup);
  auto apart = client.Lookup("world", "x", core::kTimeZero, kTimeout);
  ASSERT_FALSE(apart.ok());
  EXPECT_EQ(apart.error().code, ErrorCode::kConnectivity);
  auto future = client.Lookup("world", "base", Sec(5), kTimeout);
  ASSERT_FALSE(future.ok());
  EXPECT_EQ(future.error().code, ErrorCode::kExtrapolation);
  EXPECT_EQ(future.error().extrapolation, core::ExtrapolationKind::kFuture);
  auto past = client.Lookup("world", "base", Sec(0.5), kTimeout);
  ASSERT_FALSE(past.ok());
  EXPECT_EQ(past.error().extrapolation, core::ExtrapolationKind::kPast);
  auto bad_name = client.Set("world", "/slash", Sec(1), Tr(0, 0, 0), false, kTimeout);
  ASSERT_FALSE(bad_name.ok());
  EXPECT_EQ(bad_name.error().code, ErrorCode::kInvalidArgument);
  auto waited = client.WaitForTransform("world", "never", core::kTimeZero, 200ms);
  ASSERT_FALSE(waited.ok());
  EXPECT_EQ(waited.error().code, ErrorCode::kTimeout) << waited.error().message;

  // batch: answered in order, errors in place
  std::vector<core::Request> batch;
  batch.push_back(core::LookupRequest{{"world", "laser", Sec(1.5), std::nullopt}});
  batch.push_back(core::LookupRequest{{"world", "nowhere", core::kTimeZero, std::nullopt}});
  batch.push_back(core::FramesRequest{});
  batch.push_back(conv);
  auto replies = client.Batch(batch, kTimeout);
  ASSERT_EQ(replies.size(), 4u);
  EXPECT_TRUE(std::holds_alternative<core::LookupReply>(replies[0]));
  ASSERT_TRUE(std::holds_alternative<core::Error>(replies[1]));
  EXPECT_EQ(std::get<core::Error>(replies[1]).code, ErrorCode::kLookup);
  EXPECT_TRUE(std::holds_alternative<core::FramesReply>(replies[2]));
  EXPECT_TRUE(std::holds_alternative<core::ConvertReply>(replies[3]));

  // async
  std::vector<std::future<Client::StampedResult>> futures;
  for (int i = 0; i < 20; ++i) futures.push_back(client.LookupAsync("world", "laser", Sec(1 + i * 0.05), kTimeout));
  for (int i = 0; i < 20; ++i) {
    auto r = futures[static_cast<std::size_t>(i)].get();
    ASSERT_OK(r);
    EXPECT_NEAR(r->X_target_source.translation().x(), 1 + i * 0.05, 1e-9);
  }
  auto can_async = client.CanTransformAsync("world", "laser", core::kTimeZero, kTimeout).get();
  ASSERT_OK(can_async);
  EXPECT_TRUE(can_async->possible());
  EXPECT_EQ(client.foreign_replies(), 0u);
  EXPECT_EQ(server.Stop(), 0);
}

TEST(ServiceTest, WaitForTransformIsAnsweredWhenTheDataArrives) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  Client publisher(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_TRUE(publisher.WaitForServer(10s));
  const auto start = std::chrono::steady_clock::now();
  auto pending = client.WaitForTransformAsync("world", "late", core::kTimeZero, 5s);
  std::this_thread::sleep_for(300ms);
  ASSERT_OK(publisher.Set("world", "late", Sec(3), Tr(4, 0, 0), false, kTimeout));
  auto r = pending.get();
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_OK(r);
  EXPECT_NEAR(r->X_target_source.translation().x(), 4, 1e-12);
  EXPECT_LT(elapsed, 2s);
  // Already possible: answered at once.
  auto now = client.WaitForTransform("world", "late", core::kTimeZero, 1s);
  ASSERT_OK(now);
}

TEST(ServiceTest, PoseStreamsFromConfigAndAtRunTime) {
  const std::string config_path = ::testing::TempDir() + "/fg_pose_streams.json";
  {
    std::ofstream out(config_path);
    out << R"({"staticTransforms":[{"parent":"base","child":"mount","translation":{"z":0.25}}],)"
        << R"("poseStreams":[{"name":"cfg","target":"world","source":"mount","rateHz":50}]})";
  }
  ServerProcess server(TestDomain(), {"--config", config_path});
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));

  std::mutex mutex;
  std::vector<PoseUpdate> cfg_samples, rt_samples, bad_samples;
  auto sub_cfg = client.SubscribePose("cfg", [&](const PoseUpdate& u) {
    std::lock_guard lock(mutex);
    cfg_samples.push_back(u);
  });
  auto sub_rt = client.SubscribePose("rt", [&](const PoseUpdate& u) {
    std::lock_guard lock(mutex);
    rt_samples.push_back(u);
  });
  auto sub_bad = client.SubscribePose("bad", [&](const PoseUpdate& u) {
    std::lock_guard lock(mutex);
    bad_samples.push_back(u);
  });
  ASSERT_OK(client.CreatePoseStream("rt", "world", "mount", 0, kTimeout));
  ASSERT_OK(client.CreatePoseStream("bad", "world", "nowhere", 50, kTimeout));
  EXPECT_FALSE(client.CreatePoseStream("rt", "world", "mount", 0, kTimeout).ok());  // duplicate
  std::this_thread::sleep_for(300ms);  // subscriptions matched

  for (int i = 1; i <= 10; ++i) {
    ASSERT_OK(client.Set("world", "base", Sec(i), Tr(i, 0, 0), false, kTimeout));
    std::this_thread::sleep_for(40ms);
  }
  std::this_thread::sleep_for(200ms);
  auto stats = client.Stats(kTimeout);
  ASSERT_OK(stats);
  EXPECT_GT(stats->pose_failures, 0u);
  EXPECT_EQ(stats->pose_streams, 3u);
  {
    std::lock_guard lock(mutex);
    // On change: exactly one sample per new stamp, in order.
    EXPECT_EQ(rt_samples.size(), 10u) << "cfg " << cfg_samples.size() << " bad " << bad_samples.size() << " received " << sub_rt->received();
    for (std::size_t i = 0; i < rt_samples.size(); ++i) {
      EXPECT_EQ(rt_samples[i].stamp, Sec(static_cast<double>(i + 1)));
      EXPECT_NEAR(rt_samples[i].X_target_source.translation().x(), static_cast<double>(i + 1), 1e-12);
      EXPECT_NEAR(rt_samples[i].X_target_source.translation().z(), 0.25, 1e-12);
    }
    // At rate: several samples, never the same stamp twice (no stale pose republished).
    EXPECT_GE(cfg_samples.size(), 5u);
    std::set<core::TimePoint> stamps;
    for (const auto& s : cfg_samples) EXPECT_TRUE(stamps.insert(s.stamp).second) << "stale pose republished";
    for (std::size_t i = 1; i < cfg_samples.size(); ++i) EXPECT_GT(cfg_samples[i].seq, cfg_samples[i - 1].seq);
    EXPECT_TRUE(bad_samples.empty());
  }
  ASSERT_OK(client.DeletePoseStream("rt", kTimeout));
  EXPECT_FALSE(client.DeletePoseStream("rt", kTimeout).ok());
}

TEST(ServiceTest, StaticDataPublishedBeforeTheServerStartedIsReceived) {
  Client client(Options(TestDomain()));
  StaticBroadcaster statics(client);
  statics.SendTransform("robot", "camera_mount", Tr(0.1, 0, 0.4));
  statics.SendTransform("robot", "lidar_mount", Tr(0, 0, 0.6));  // republishes both
  std::this_thread::sleep_for(200ms);
  ServerProcess server(TestDomain());
  ASSERT_TRUE(client.WaitForServer(10s));
  auto r = client.WaitForTransform("lidar_mount", "camera_mount", core::kTimeZero, 5s);
  ASSERT_OK(r);
  EXPECT_NEAR(r->X_target_source.translation().x(), 0.1, 1e-12);
  EXPECT_NEAR(r->X_target_source.translation().z(), -0.2, 1e-12);
}

TEST(ServiceTest, AnswersFromRos2LayoutTfSamples) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));

  transport::Participant ros(static_cast<dds_domainid_t>(TestDomain()));
  transport::Entity tf_topic = transport::CreateTopic(ros.get(), &tf2_msgs_msg_dds__TFMessage__desc, transport::kRosTfTopic);
  transport::Entity tf_static_topic =
      transport::CreateTopic(ros.get(), &tf2_msgs_msg_dds__TFMessage__desc, transport::kRosTfStaticTopic);
  transport::Entity tf_writer(dds_create_writer(ros.get(), tf_topic.get(), transport::RosTfWriterQos().get(), nullptr),
                              "dds_create_writer");
  transport::Entity static_writer(
      dds_create_writer(ros.get(), tf_static_topic.get(), transport::RosTfStaticWriterQos().get(), nullptr),
      "dds_create_writer");
  // Wait until the server's readers have matched.
  for (int i = 0; i < 500; ++i) {
    dds_publication_matched_status_t a{}, b{};
    dds_get_publication_matched_status(tf_writer.get(), &a);
    dds_get_publication_matched_status(static_writer.get(), &b);
    if (a.current_count > 0 && b.current_count > 0) break;
    std::this_thread::sleep_for(10ms);
  }
  // A TFMessage exactly as rmw_cyclonedds lays it out: header{stamp{sec,nanosec}, frame_id},
  // child_frame_id, transform{translation{x,y,z}, rotation{x,y,z,w}}.
  char map[] = "map", base[] = "base_link", laser[] = "laser";
  geometry_msgs_msg_dds__TransformStamped_ t{};
  t.header.stamp = {1, 500000000};
  t.header.frame_id = map;
  t.child_frame_id = base;
  t.transform.translation = {1, 2, 3};
  t.transform.rotation = {0, 0, std::sin(std::numbers::pi / 4), std::cos(std::numbers::pi / 4)};
  tf2_msgs_msg_dds__TFMessage_ msg{};
  msg.transforms._buffer = &t;
  msg.transforms._length = msg.transforms._maximum = 1;
  ASSERT_GE(dds_write(tf_writer.get(), &msg), 0);
  geometry_msgs_msg_dds__TransformStamped_ s{};
  s.header.frame_id = base;
  s.child_frame_id = laser;
  s.transform.translation = {0.5, 0, 0};
  s.transform.rotation = {0, 0, 0, 1};
  msg.transforms._buffer = &s;
  ASSERT_GE(dds_write(static_writer.get(), &msg), 0);

  auto r = client.WaitForTransform("map", "laser", Sec(1.5), 3s);
  ASSERT_OK(r);
  // p_map_laser = (1,2,3) + Rz(90°)·(0.5,0,0) = (1, 2.5, 3)
  EXPECT_NEAR(r->X_target_source.translation().x(), 1, 1e-12);
  EXPECT_NEAR(r->X_target_source.translation().y(), 2.5, 1e-12);
  EXPECT_NEAR(r->X_target_source.translation().z(), 3, 1e-12);
  EXPECT_EQ(r->stamp, Sec(1.5));
}

TEST(ServiceTest, ConcurrentClientsGetOnlyTheirOwnReplies) {
  ServerProcess server(TestDomain());
  constexpr int kClients = 3;
  constexpr int kThreads = 2;
  constexpr int kCalls = 150;
  std::vector<std::unique_ptr<Client>> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.push_back(std::make_unique<Client>(Options(TestDomain())));
    ASSERT_TRUE(clients.back()->WaitForServer(10s));
    ASSERT_OK(clients.back()->Set("world", core::StrCat("c", std::to_string(c)), core::kTimeZero, Tr(c, 0, 0), true, kTimeout));
  }
  std::atomic<int> wrong{0}, failed{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < kClients; ++c) {
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, c] {
        for (int i = 0; i < kCalls; ++i) {
          auto r = clients[static_cast<std::size_t>(c)]->Lookup("world", core::StrCat("c", std::to_string(c)), core::kTimeZero, kTimeout);
          if (!r) {
            ++failed;
          } else if (std::abs(r->X_target_source.translation().x() - c) > 1e-12) {
            ++wrong;
          }
        }
      });
    }
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(wrong.load(), 0);
  for (auto& c : clients) {
    EXPECT_EQ(c->foreign_replies(), 0u);
    EXPECT_EQ(c->late_replies(), 0u);
  }
}

// The client's reader-side reply filter (transport::ClientChannel::Filter) on its own: partitions
// keep other clients' replies away already, so the other tests cannot tell whether the filter
// works. Here a raw writer in this client's own reply partition writes a reply keyed with another
// client id, then one keyed with this client's id for a call it never made: once the second has
// arrived (counted as a late reply), the first has been delivered too (one writer, reliable, in
// order), and the filter must have dropped it before the client took it (foreign_replies()
// counts what got through).
TEST(ServiceTest, ReplyFilterDropsRepliesKeyedForAnotherClient) {
  Client client(Options(TestDomain()));  // no server: the raw writer below is the only one replying
  const transport::Guid128 self{client.id().hi, client.id().lo};
  transport::Participant participant(static_cast<dds_domainid_t>(TestDomain()));
  transport::Entity topic = transport::CreateTopic(participant.get(), &framegraph_wire_Reply_desc, transport::kReplyTopic);
  const std::string partition = transport::ReplyPartition(self);
  transport::Entity publisher(
      dds_create_publisher(participant.get(), transport::Qos().Partition(partition.c_str()).get(), nullptr),
      "dds_create_publisher(reply)");
  transport::Entity writer(dds_create_writer(publisher.get(), topic.get(), transport::ReplyWriterQos().get(), nullptr),
                           "dds_create_writer(reply)");
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  dds_publication_matched_status_t matched{};
  while (dds_get_publication_matched_status(writer.get(), &matched) >= 0 && matched.current_count == 0 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_GT(matched.current_count, 0u) << "the raw reply writer never matched the client's reply reader";

  // Another client whose id shares this one's GUID prefix: its replies go to this very partition.
  framegraph_wire_Reply foreign{};
  foreign.client_hi = self.hi;
  foreign.client_lo = self.lo ^ 0x1;
  foreign.seq = 1;
  ASSERT_EQ(transport::ReplyPartition({foreign.client_hi, foreign.client_lo}), partition);
  framegraph_wire_Reply own{};
  own.client_hi = self.hi;
  own.client_lo = self.lo;
  own.seq = std::uint64_t{1} << 62;  // a call this client never made: counted as a late reply
  for (int i = 0; i < 3; ++i) transport::CheckDds(dds_write(writer.get(), &foreign), "dds_write(foreign reply)");
  transport::CheckDds(dds_write(writer.get(), &own), "dds_write(own reply)");
  while (client.late_replies() == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(client.late_replies(), 1u) << "the reply keyed for this client never arrived";
  EXPECT_EQ(client.foreign_replies(), 0u) << "replies keyed for another client got past the filter";
}

TEST(ServiceTest, ClientRecoversAfterServerRestart) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_OK(client.Set("world", "base", core::kTimeZero, Tr(1, 0, 0), true, kTimeout));
  ASSERT_OK(client.Lookup("world", "base", core::kTimeZero, kTimeout));

  server.Kill();
  const auto t0 = std::chrono::steady_clock::now();
  auto during = client.Lookup("world", "base", core::kTimeZero, 500ms);
  ASSERT_FALSE(during.ok());
  EXPECT_EQ(during.error().code, ErrorCode::kTimeout) << during.error().message;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);  // failed, did not hang
  // An async call in the outage fails at its deadline too: the reaper, asleep while no async
  // call was outstanding, must be woken by this one.
  auto async_during = std::async(std::launch::async, [&client] {
    return client.LookupAsync("world", "base", core::kTimeZero, 300ms).get();
  });
  ASSERT_EQ(async_during.wait_for(5s), std::future_status::ready) << "async call hung past its deadline";
  const auto async_result = async_during.get();
  ASSERT_FALSE(async_result.ok());
  EXPECT_EQ(async_result.error().code, ErrorCode::kTimeout) << async_result.error().message;

  server.Start();
  // No reconnect call: the same client object keeps working once the new server is up.
  bool ok = false;
  for (int i = 0; i < 100 && !ok; ++i) {
    ok = client.Set("world", "base", core::kTimeZero, Tr(2, 0, 0), true, 200ms).ok();
  }
  ASSERT_TRUE(ok);
  auto after = client.Lookup("world", "base", core::kTimeZero, kTimeout);
  ASSERT_OK(after);
  EXPECT_NEAR(after->X_target_source.translation().x(), 2, 1e-12);
}

// Sends a raw wire request (what a buggy or hostile client could send) and returns the results.
std::vector<core::ServiceResult> RawCall(int domain, const std::vector<framegraph_wire_Op>& ops) {
  transport::Participant participant(static_cast<dds_domainid_t>(domain));
  std::promise<std::vector<core::ServiceResult>> promise;
  std::atomic<bool> got{false};
  transport::ClientChannel channel(participant.get(), [&](const framegraph_wire_Reply& reply) {
    std::vector<core::ServiceResult> results;
    for (std::uint32_t i = 0; i < reply.results._length; ++i) results.push_back(transport::FromWire(reply.results._buffer[i]));
    if (!got.exchange(true)) promise.set_value(std::move(results));
  });
  EXPECT_TRUE(channel.WaitConnected(10s));
  framegraph_wire_Request request{};
  request.header = {channel.id().hi, channel.id().lo, 1};
  request.ops._buffer = const_cast<framegraph_wire_Op*>(ops.data());
  request.ops._length = request.ops._maximum = static_cast<std::uint32_t>(ops.size());
  EXPECT_TRUE(channel.TrySend(request));  // a fresh writer has nothing unacknowledged to throttle it
  auto f = promise.get_future();
  if (f.wait_for(5s) != std::future_status::ready) return {};
  return f.get();
}

// A raw op of `kind` with no arguments set (what the union carries for kinds it has no member for).
framegraph_wire_Op RawOp(std::uint32_t kind) {
  framegraph_wire_Op op{};
  op._d = kind;
  return op;
}

// An async call made before any server matched runs on a starter thread; destroying the client
// then must fail the call cleanly rather than leave the thread using a freed channel.
TEST(ServiceTest, DestroyingAClientFailsItsUnsentAsyncCalls) {
  std::vector<std::future<Client::StampedResult>> futures;
  {
    Client client(Options(TestDomain()));  // no server on this domain
    for (int i = 0; i < 4; ++i) futures.push_back(client.LookupAsync("world", "base", core::kTimeZero, 30s));
  }
  for (auto& f : futures) {
    auto r = f.get();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::kTimeout);
    EXPECT_NE(r.error().message.find("client destroyed"), std::string::npos) << r.error().message;
  }
}

// Callback-style calls that start the next call from their completion, 8 chains in flight: the
// completions run on Cyclone's receive thread, so this also drives the request writer into
// Cyclone's throttling, which must neither stall the thread nor lose a call (each chain would
// then stop short or time out).
TEST(ServiceTest, CompletionCallbacksKeepCallsInFlight) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_OK(client.Set("world", "arm", Sec(1), Tr(2, 0, 0), true, kTimeout));

  constexpr int kChains = 8;
  constexpr int kCallsPerChain = 150;
  struct Chain {
    int started = 0;
    int ok = 0;
    std::vector<std::string> failures;
  };
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<Chain> chains(kChains);
  int chains_done = 0;
  bool ran_on_caller = false;
  const auto caller = std::this_thread::get_id();
  // Big requests (a batch of 256 lookups, ~20 kB), 8 in flight: more unacknowledged data than
  // Cyclone's initial WHC high-water mark (30 kB).
  // One op copied 256 times (built in place in a loop, g++ 12 -O3 reports a false
  // -Wmaybe-uninitialized on an unused alternative of the variant).
  const core::ServiceOp lookup = core::Request(core::LookupRequest{core::TransformQuery{"world", "arm", core::kTimeZero, std::nullopt}});
  const std::vector<core::ServiceOp> batch(256, lookup);
  std::function<void(int)> next = [&](int c) {
    ++chains[static_cast<std::size_t>(c)].started;
    client.CallAsync(batch, 10s, [&, c](std::vector<core::ServiceResult> results) {
      std::lock_guard lock(mutex);
      Chain& chain = chains[static_cast<std::size_t>(c)];
      if (std::this_thread::get_id() == caller) ran_on_caller = true;
      const auto* first = results.size() == batch.size() ? std::get_if<core::LookupReply>(&core::AsReply(results.back())) : nullptr;
      if (first != nullptr && std::abs(first->transform.X_target_source.translation().x() - 2) < 1e-12) {
        ++chain.ok;
      } else if (chain.failures.size() < 3) {
        chain.failures.push_back(results.size() == 1 && core::IsError(core::AsReply(results[0]))
                                     ? std::get<core::Error>(core::AsReply(results[0])).message
                                     : "wrong reply (" + std::to_string(results.size()) + " results)");
      }
      if (chain.started < kCallsPerChain) {
        next(c);
      } else if (++chains_done == kChains) {
        cv.notify_all();
      }
    });
  };
  {
    std::lock_guard lock(mutex);
    for (int c = 0; c < kChains; ++c) next(c);
  }
  std::unique_lock lock(mutex);
  ASSERT_TRUE(cv.wait_for(lock, 60s, [&] { return chains_done == kChains; })) << chains_done << " chains ended";
  EXPECT_FALSE(ran_on_caller);
  for (const Chain& chain : chains) {
    EXPECT_EQ(chain.ok, kCallsPerChain) << (chain.failures.empty() ? "" : chain.failures.front());
  }
  EXPECT_EQ(client.late_replies(), 0u);
  // The big batches once made Cyclone throttle the (KEEP_ALL) request writer; since the writer is
  // KEEP_LAST (transport/src/topics.cc) it is not throttled, and nothing is lost either way.
  RecordProperty("throttled_sends", std::to_string(client.throttled_sends()));
  std::printf("throttled sends, retried: %llu\n", static_cast<unsigned long long>(client.throttled_sends()));
  lock.unlock();
  EXPECT_EQ(server.Stop(), 0);
}

// A callback-style call that cannot even be sent completes on another thread, never inside the
// CallAsync on the caller's (which may hold a lock the callback takes); one against no server
// completes with kTimeout by its deadline.
TEST(ServiceTest, CompletionCallbacksOfFailedCallsRunLaterOnAnotherThread) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  std::vector<core::ServiceOp> too_many(transport::kMaxBatchOps + 1, core::ServiceOp(core::PingOp{}));
  std::promise<std::vector<core::ServiceResult>> failed;
  std::thread::id completion_thread;
  client.CallAsync(std::move(too_many), kTimeout, [&](std::vector<core::ServiceResult> results) {
    completion_thread = std::this_thread::get_id();
    failed.set_value(std::move(results));
  });
  auto results = failed.get_future().get();
  EXPECT_NE(completion_thread, std::this_thread::get_id());
  ASSERT_FALSE(results.empty());
  ASSERT_TRUE(std::holds_alternative<core::Error>(core::AsReply(results[0])));
  EXPECT_EQ(std::get<core::Error>(core::AsReply(results[0])).code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(server.Stop(), 0);

  // The server is gone now: a call's completion is its timeout, at its deadline.
  std::promise<Client::StampedResult> timed_out;
  const auto start = std::chrono::steady_clock::now();
  client.LookupAsync("world", "arm", core::kTimeZero, 300ms,
                     [&](Client::StampedResult r) { timed_out.set_value(std::move(r)); });
  auto future = timed_out.get_future();
  ASSERT_EQ(future.wait_for(10s), std::future_status::ready);
  const auto r = future.get();
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kTimeout) << r.error().message;
  EXPECT_GE(elapsed, 300ms);
}

// The reaper sleeps until the earliest deadline it knows of: a call due sooner, made while a
// longer one is outstanding, must wake it. The server is stopped (SIGSTOP), not gone, so both
// calls are sent and matched and only the reaper can end them.
TEST(ServiceTest, AShortAsyncCallTimesOutOnTimeBehindALongOne) {
  ServerProcess server(TestDomain());
  // Both outlive the client, whose destructor completes whatever is still pending.
  std::promise<Client::StampedResult> long_call;
  std::promise<Client::StampedResult> short_call;
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_OK(client.Set("world", "arm", core::kTimeZero, Tr(1, 0, 0), true, kTimeout));
  ASSERT_OK(client.Lookup("world", "arm", core::kTimeZero, kTimeout));
  ASSERT_EQ(kill(server.pid(), SIGSTOP), 0);

  client.LookupAsync("world", "arm", core::kTimeZero, 60s,
                     [&](Client::StampedResult r) { long_call.set_value(std::move(r)); });
  std::this_thread::sleep_for(50ms);  // the reaper now sleeps towards the 60 s deadline
  const auto start = std::chrono::steady_clock::now();
  client.LookupAsync("world", "arm", core::kTimeZero, 300ms,
                     [&](Client::StampedResult r) { short_call.set_value(std::move(r)); });
  auto future = short_call.get_future();
  const bool ready = future.wait_for(10s) == std::future_status::ready;
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_EQ(kill(server.pid(), SIGCONT), 0);
  ASSERT_TRUE(ready) << "the 300 ms call was still pending after 10 s";
  const auto r = future.get();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kTimeout) << r.error().message;
  EXPECT_GE(elapsed, 300ms);
  EXPECT_LT(elapsed, 2s);

  // The long call is still outstanding and answers once the server runs again.
  auto long_future = long_call.get_future();
  ASSERT_EQ(long_future.wait_for(20s), std::future_status::ready);
  const auto long_result = long_future.get();
  EXPECT_TRUE(long_result.ok()) << Msg(long_result.error());
  EXPECT_EQ(server.Stop(), 0);
}

// Destroying a Client while a completion keeps restarting calls: the chain ends with a
// "client destroyed" completion (no call is left behind, nothing runs on a freed client).
TEST(ServiceTest, DestroyingAClientEndsItsCallbackChains) {
  ServerProcess server(TestDomain());
  std::mutex mutex;
  int ok = 0;
  std::vector<std::string> ends;
  std::function<void()> next;  // outlives the client: its completions call it until the end
  {
    Client client(Options(TestDomain()));
    ASSERT_TRUE(client.WaitForServer(10s));
    ASSERT_OK(client.Set("world", "arm", Sec(1), Tr(2, 0, 0), true, kTimeout));
    next = [&] {
      client.LookupAsync("world", "arm", core::kTimeZero, 10s, [&](Client::StampedResult r) {
        {
          std::lock_guard lock(mutex);
          if (!r.ok()) {
            ends.push_back(r.error().message);
            return;
          }
          ++ok;
        }
        next();  // restart on success only
      });
    };
    for (int i = 0; i < 4; ++i) next();
    std::this_thread::sleep_for(300ms);
  }
  std::lock_guard lock(mutex);
  EXPECT_GT(ok, 0);
  ASSERT_EQ(ends.size(), 4u);  // each chain ended exactly once
  for (const auto& e : ends) EXPECT_NE(e.find("client destroyed"), std::string::npos) << e;
  EXPECT_EQ(server.Stop(), 0);
}

TEST(ServiceTest, BadInputGetsErrorRepliesAndTheServerStaysUp) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));

  // Unknown op kind.
  auto unknown = RawCall(TestDomain(), {RawOp(99)});
  ASSERT_EQ(unknown.size(), 1u);
  ASSERT_TRUE(core::IsError(core::AsReply(unknown[0])));
  EXPECT_EQ(std::get<core::Error>(core::AsReply(unknown[0])).code, ErrorCode::kInvalidArgument);
  EXPECT_NE(std::get<core::Error>(core::AsReply(unknown[0])).message.find("99"), std::string::npos);

  // Oversized batch: one error.
  std::vector<framegraph_wire_Op> big(transport::kMaxBatchOps + 1, RawOp(6));
  auto oversized = RawCall(TestDomain(), big);
  ASSERT_EQ(oversized.size(), 1u);
  ASSERT_TRUE(core::IsError(core::AsReply(oversized[0])));
  EXPECT_NE(std::get<core::Error>(core::AsReply(oversized[0])).message.find("limit"), std::string::npos);
  // A batch at the limit is fine.
  std::vector<framegraph_wire_Op> at_limit(transport::kMaxBatchOps, RawOp(13));
  at_limit[0] = RawOp(6);
  auto full = RawCall(TestDomain(), at_limit);
  ASSERT_EQ(full.size(), transport::kMaxBatchOps);
  EXPECT_FALSE(core::IsError(core::AsReply(full[0])));
  EXPECT_TRUE(core::IsError(core::AsReply(full[1])));  // ping is not batchable

  // Empty request.
  auto empty = RawCall(TestDomain(), {});
  ASSERT_EQ(empty.size(), 1u);
  EXPECT_TRUE(core::IsError(core::AsReply(empty[0])));

  // NaN and invalid names, by request...
  core::SetRequest nan = MakeSet("world", "n", Sec(1), Tr(0, 0, 0), false);
  nan.p_PoCo_P.x() = std::nan("");
  auto r = client.Execute(nan, kTimeout);
  ASSERT_TRUE(core::IsError(r));
  EXPECT_EQ(std::get<core::Error>(r).code, ErrorCode::kInvalidArgument);
  core::SetRequest zero_q = MakeSet("world", "n", Sec(1), Tr(0, 0, 0), false);
  zero_q.q_PC = {0, 0, 0, 0};
  EXPECT_TRUE(core::IsError(client.Execute(zero_q, kTimeout)));
  // Invalid source names, with a known target (tf2 checks the target first): tf2's codes and texts.
  ASSERT_FALSE(core::IsError(client.Execute(MakeSet("world", "named", Sec(1), Tr(0, 0, 0), true), kTimeout)));
  struct BadName {
    const char* name;
    ErrorCode code;
    const char* text;
  };
  for (const BadName& c : {BadName{"", ErrorCode::kInvalidArgument, "frame_ids cannot be empty"},
                           BadName{"/lead", ErrorCode::kInvalidArgument, "frame_ids cannot start with a '/'"},
                           BadName{"white space", ErrorCode::kLookup, "does not exist"}}) {
    auto bad = client.Lookup("world", c.name, core::kTimeZero, kTimeout);
    ASSERT_FALSE(bad.ok()) << c.name;
    EXPECT_EQ(bad.error().code, c.code) << c.name;
    EXPECT_NE(bad.error().message.find(c.text), std::string::npos) << bad.error().message;
    EXPECT_NE(bad.error().message.find("source_frame"), std::string::npos) << bad.error().message;
  }
  EXPECT_FALSE(client.CreatePoseStream("s", "world", "bad name", 10, kTimeout).ok());
  EXPECT_FALSE(client.CreatePoseStream("s", "world", "ok", -1, kTimeout).ok());

  // ... and on the topic: counted drops, the graph untouched.
  Broadcaster tf(client);
  for (int i = 0; i < 200 && !tf.Matched(); ++i) std::this_thread::sleep_for(10ms);
  core::SetRequest bad_sample = MakeSet("world", "dropped", Sec(1), Tr(0, 0, 0), false);
  bad_sample.q_PC = {std::nan(""), 0, 0, 0};
  tf.SendTransforms({bad_sample, MakeSet("world", "kept", Sec(1), Tr(1, 0, 0), false),
                     MakeSet("/bad", "x", Sec(1), Tr(1, 0, 0), false)});
  auto kept = client.WaitForTransform("world", "kept", core::kTimeZero, 3s);
  ASSERT_OK(kept);
  EXPECT_FALSE(client.Lookup("world", "dropped", core::kTimeZero, kTimeout).ok());
  auto stats = client.Stats(kTimeout);
  ASSERT_OK(stats);
  EXPECT_GE(stats->dropped_samples, 2u);

  EXPECT_TRUE(client.WaitForServer(2s));
  EXPECT_TRUE(server.Running());
  EXPECT_EQ(server.Stop(), 0);
}

// Structural text of a reply, every number at full precision, for reply-for-reply comparison.
std::string Describe(const core::Reply& reply) {
  char buf[256];
  std::string out;
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.17g,", v);
    out += buf;
  };
  auto time = [&](core::TimePoint t) { out += std::to_string(core::ToNanoseconds(t)) + ","; };
  auto transform = [&](const RigidTransform& X) {
    for (int i = 0; i < 3; ++i) num(X.translation()[i]);
    const auto& q = X.rotation().quaternion();
    num(q.w()), num(q.x()), num(q.y()), num(q.z());
  };
  auto error = [&](const core::Error& e) {
    out += "error:" + std::string(core::ToString(e.code)) + ":" + std::string(core::ToString(e.extrapolation)) + ":" +
           e.message;
  };
  out += std::to_string(reply.index()) + ":";
  if (const auto* e = std::get_if<core::Error>(&reply)) error(*e);
  if (const auto* l = std::get_if<core::LookupReply>(&reply)) {
    time(l->transform.stamp);
    transform(l->transform.X_target_source);
  }
  if (const auto* c = std::get_if<core::CanTransformReply>(&reply)) {
    out += c->possible() ? "possible" : "impossible:";
    if (c->reason) error(*c->reason);
  }
  if (const auto* t = std::get_if<core::TransformPointReply>(&reply)) {
    time(t->stamp);
    if (const auto* p = std::get_if<Eigen::Vector3d>(&t->output)) {
      for (int i = 0; i < 3; ++i) num((*p)[i]);
    } else {
      const auto& pose = std::get<core::PoseOutput>(t->output);
      transform(RigidTransform(pose.orientation, pose.position));
    }
  }
  if (const auto* f = std::get_if<core::FramesReply>(&reply)) {
    for (const auto& info : f->frames) {
      out += info.name + "<" + info.parent + (info.is_static ? ",s," : ",d,");
      time(info.latest_stamp);
      time(info.oldest_stamp);
      out += std::to_string(info.sample_count) + "," + info.authority + ";";
    }
  }
  if (const auto* c = std::get_if<core::ConvertReply>(&reply)) {
    out += std::to_string(c->result.index()) + (c->gimbal_lock ? ",lock," : ",");
    std::visit(
        [&](const auto& v) {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, core::QuaternionRep>) {
            num(v.q.w), num(v.q.x), num(v.q.y), num(v.q.z);
          } else if constexpr (std::is_same_v<T, core::MatrixRep>) {
            for (const auto& row : v.rows)
              for (double x : row) num(x);
          } else if constexpr (std::is_same_v<T, core::EulerRep>) {
            out += v.sequence + (v.degrees ? ",deg," : ",rad,");
            for (double a : v.angles) num(a);
          } else if constexpr (std::is_same_v<T, core::RpyRep>) {
            num(v.roll), num(v.pitch), num(v.yaw);
            out += v.degrees ? "deg" : "rad";
          } else if constexpr (std::is_same_v<T, core::AxisAngleRep>) {
            for (int i = 0; i < 3; ++i) num(v.axis[i]);
            num(v.angle);
            out += v.degrees ? "deg" : "rad";
          } else {
            for (int i = 0; i < 3; ++i) num(v.rotation_vector[i]);
          }
        },
        c->result);
  }
  return out;
}

std::vector<core::Request> Scenario(std::size_t n) {
  std::vector<core::Request> out;
  std::uint64_t state = 12345;
  auto rnd = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  const std::vector<std::string> frames = {"world", "odom", "base", "laser", "camera", "arm", "tool", "ghost", "/bad"};
  const std::vector<std::pair<int, int>> edges = {{0, 1}, {1, 2}, {2, 3}, {2, 4}, {2, 5}, {5, 6}};
  const std::vector<std::string> sequences = {"ZYX", "xyz", "ZXZ", "yzy", "XYZ", "QQQ"};
  while (out.size() < n) {
    const double u = rnd();
    auto frame = [&] { return frames[static_cast<std::size_t>(rnd() * static_cast<double>(frames.size()))]; };
    auto time = [&] { return rnd() < 0.2 ? core::kTimeZero : Sec(std::floor(rnd() * 120) / 10.0); };
    if (u < 0.3) {
      const auto& e = edges[static_cast<std::size_t>(rnd() * static_cast<double>(edges.size()))];
      core::SetRequest s;
      s.parent = frames[static_cast<std::size_t>(e.first)];
      s.child = frames[static_cast<std::size_t>(e.second)];
      s.is_static = e.second == 3 || e.second == 4;
      s.stamp = s.is_static ? core::kTimeZero : Sec(std::floor(rnd() * 100) / 10.0);
      s.p_PoCo_P = {rnd() * 4 - 2, rnd() * 4 - 2, rnd()};
      s.q_PC = {rnd() - 0.5, rnd() - 0.5, rnd() - 0.5, rnd() - 0.5};
      if (rnd() < 0.03) s.q_PC = {0, 0, 0, 0};
      out.push_back(s);
    } else if (u < 0.55) {
      out.push_back(core::LookupRequest{{frame(), frame(), time(), std::nullopt}});
    } else if (u < 0.62) {
      out.push_back(core::LookupRequest{{frame(), frame(), time(), core::TimeTravel{time(), frame()}}});
    } else if (u < 0.72) {
      out.push_back(core::CanTransformRequest{{frame(), frame(), time(), std::nullopt}});
    } else if (u < 0.8) {
      out.push_back(core::TransformPointRequest{{frame(), frame(), time(), std::nullopt},
                                                Eigen::Vector3d(rnd(), rnd(), rnd())});
    } else if (u < 0.85) {
      core::PoseInput pose;
      pose.position = {rnd(), rnd(), rnd()};
      pose.orientation = {rnd(), rnd(), rnd(), rnd()};
      out.push_back(core::TransformPointRequest{{frame(), frame(), time(), std::nullopt}, pose});
    } else if (u < 0.88) {
      out.push_back(core::FramesRequest{});
    } else {
      core::ConvertRequest c;
      const double k = rnd();
      if (k < 0.2) {
        c.from = core::QuaternionRep{{rnd() - 0.5, rnd() - 0.5, rnd() - 0.5, rnd() - 0.5}};
      } else if (k < 0.4) {
        c.from = core::RpyRep{rnd() * 6 - 3, rnd() < 0.1 ? std::numbers::pi / 2 : rnd() * 3 - 1.5, rnd() * 6 - 3, false};
      } else if (k < 0.6) {
        c.from = core::EulerRep{sequences[static_cast<std::size_t>(rnd() * 6)], {rnd() * 90, rnd() * 90, rnd() * 90}, true};
      } else if (k < 0.8) {
        c.from = core::AxisAngleRep{Eigen::Vector3d(rnd(), rnd(), rnd()), rnd() * 3, false};
      } else {
        c.from = core::RotationVectorRep{Eigen::Vector3d(rnd(), rnd(), rnd())};
      }
      c.to = static_cast<core::RotationKind>(static_cast<int>(rnd() * 6));
      if (c.to == core::RotationKind::kEuler) c.sequence = sequences[static_cast<std::size_t>(rnd() * 5)];
      c.degrees = rnd() < 0.5;
      out.push_back(c);
    }
  }
  return out;
}

TEST(ServiceTest, RemoteRepliesEqualLocalRepliesOnAGeneratedScenario) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  const std::vector<core::Request> scenario = Scenario(1200);
  core::FrameGraph local_graph;
  std::size_t errors = 0;
  // One request at a time (like `batch`), so sets are acknowledged before later lookups.
  for (std::size_t i = 0; i < scenario.size(); ++i) {
    const core::Reply local = core::Execute(local_graph, scenario[i]);
    const core::Reply remote = client.Execute(scenario[i], kTimeout);
    errors += core::IsError(local) ? 1u : 0u;
    ASSERT_EQ(Describe(remote), Describe(local)) << "request " << i << " (" << core::OpName(scenario[i]) << ")";
  }
  EXPECT_GT(errors, 50u);                    // the scenario exercises error paths too
  EXPECT_LT(errors, scenario.size() - 200);  // ... and successes
  // The same requests once more as batches against the (now identical) graphs.
  std::vector<core::Request> reads;
  for (const auto& r : scenario) {
    if (!std::holds_alternative<core::SetRequest>(r)) reads.push_back(r);
  }
  auto replies = client.Batch(reads, 5s);
  ASSERT_EQ(replies.size(), reads.size());
  for (std::size_t i = 0; i < reads.size(); ++i) {
    ASSERT_EQ(Describe(replies[i]), Describe(core::Execute(local_graph, reads[i]))) << "batched read " << i;
  }
}

TEST(ServiceTest, StatsArePublishedAtOneHertz) {
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  transport::Participant participant(static_cast<dds_domainid_t>(TestDomain()));
  transport::Entity topic = transport::CreateTopic(participant.get(), &framegraph_wire_Stats_desc, transport::kStatsTopic);
  transport::Entity reader(dds_create_reader(participant.get(), topic.get(), transport::StatsReaderQos().get(), nullptr),
                           "dds_create_reader(stats)");
  ASSERT_OK(client.Set("world", "a", Sec(1), Tr(1, 0, 0), false, kTimeout));
  for (int i = 0; i < 50; ++i) (void)client.Lookup("world", "a", core::kTimeZero, kTimeout);
  // Four samples: three periods to measure.
  std::vector<core::StatsSnapshot> got;
  const auto deadline = std::chrono::steady_clock::now() + 8s;
  while (got.size() < 4 && std::chrono::steady_clock::now() < deadline) {
    void* samples[1] = {};
    dds_sample_info_t info;
    if (dds_take(reader.get(), samples, &info, 1, 1) == 1) {
      if (info.valid_data) got.push_back(transport::FromWire(*static_cast<framegraph_wire_Stats*>(samples[0])));
      dds_return_loan(reader.get(), samples, 1);
    } else {
      std::this_thread::sleep_for(20ms);
    }
  }
  ASSERT_GE(got.size(), 4u);
  // The period, from the server's own stamps (not delivery times): about 1 s, with bounds wide
  // enough for a loaded 2-core machine (a late timer) but that a wrong period fails.
  for (std::size_t i = 1; i < got.size(); ++i) {
    const double period_s = core::ToSeconds(got[i].stamp) - core::ToSeconds(got[i - 1].stamp);
    EXPECT_GE(period_s, 0.5) << "sample " << i;
    EXPECT_LE(period_s, 2.0) << "sample " << i;
  }
  EXPECT_GE(got.back().frames, 1u);
  EXPECT_GE(got.back().requests_total, 51u);
  EXPECT_FALSE(got.back().server_id.empty());
  EXPECT_GT(got.front().reply_latency_p50_us + got.back().reply_latency_p50_us, 0);
  EXPECT_LE(got.back().reply_latency_p50_us, got.back().reply_latency_p99_us);
}

TEST(ServiceTest, BadConfigStopsStartUpNamingTheField) {
  const std::string path = ::testing::TempDir() + "/fg_bad_config.json";
  {
    std::ofstream out(path);
    out << R"({"domainId": 0, "cacheTimeS": 5, "poseStreamz": []})";
  }
  const std::string cmd = std::string(FRAMEGRAPHD_PATH) + " --config " + path + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) output += buf;
  const int status = pclose(pipe);
  EXPECT_NE(status, 0);
  EXPECT_NE(output.find("poseStreamz"), std::string::npos) << output;
}

// Issue 11, defect 4: after kill -9 a client stayed locked out of the *new* server for up to the
// old one's 10 s lease ("the request writer stayed throttled"). A killed server stays matched,
// acknowledging nothing, until its lease expires; a client with calls in flight sends them into it.
// With a KEEP_ALL request writer those piled up past Cyclone's WHC limit (500 kB at most) and every
// later write was refused until the lease ran out, new server or not. What makes it work now: the
// KEEP_LAST request writer (transport/src/topics.cc), whose history cannot hold that much, and the
// client's probe, which finds the new server within a ping (client/src/call_engine.cc). Fails with
// RequestWriterQos set back to KeepAll(): throttled sends, and the first answer ~9 s after the
// restart.
TEST(ServiceTest, ANewServerIsAnsweredSoonAfterAKill) {
  using Clock = std::chrono::steady_clock;
  ServerProcess server(TestDomain());
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  // Names long enough that the burst below is about a megabyte, short enough that a full request
  // history (kRequestHistory samples) stays under Cyclone's initial WHC mark (30 kB).
  const std::string target(150, 't');
  const std::string source(150, 's');

  // Back-to-back lookups the whole time; every answer (an error reply counts: the new server has
  // no frames) is timed.
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::vector<Clock::time_point> answers;
  std::thread looker([&] {
    while (!stop.load()) {
      auto r = client.Lookup(target, source, core::kTimeZero, 100ms);
      if (r.ok() || r.error().code != ErrorCode::kTimeout) {
        std::lock_guard lock(mutex);
        answers.push_back(Clock::now());
      }
    }
  });
  auto answered_since = [&](Clock::time_point t) -> std::optional<Clock::time_point> {
    std::lock_guard lock(mutex);
    for (auto a : answers) {
      if (a >= t) return a;
    }
    return std::nullopt;
  };
  const auto warm = Clock::now();
  while (!answered_since(warm) && Clock::now() < warm + 5s) std::this_thread::sleep_for(5ms);
  ASSERT_TRUE(answered_since(warm)) << "no answers before the kill";

  server.Kill();
  // Calls in flight when the server died: 3000 async lookups, sent at once into the dead server
  // (nothing has timed out yet, so the client still takes the path for confirmed).
  constexpr int kBurst = 3000;
  std::atomic<int> burst_done{0};
  for (int i = 0; i < kBurst; ++i) {
    client.LookupAsync(target, source, core::kTimeZero, 3s, [&](Client::StampedResult) { burst_done.fetch_add(1); });
  }
  std::this_thread::sleep_for(1s);  // the outage
  const auto restarted = Clock::now();
  server.Start();
  while (!answered_since(restarted) && Clock::now() < restarted + 15s) std::this_thread::sleep_for(5ms);
  const std::optional<Clock::time_point> first = answered_since(restarted);
  stop.store(true);
  looker.join();
  const auto burst_deadline = Clock::now() + 10s;
  while (burst_done.load() < kBurst && Clock::now() < burst_deadline) std::this_thread::sleep_for(10ms);

  ASSERT_TRUE(first.has_value()) << "the new server was not answered within 15 s";
  const double took_ms = std::chrono::duration<double, std::milli>(*first - restarted).count();
  RecordProperty("restart_to_first_answer_ms", std::to_string(took_ms));
  std::printf("new server start to first answer: %.0f ms (throttled sends %llu)\n", took_ms,
              static_cast<unsigned long long>(client.throttled_sends()));
  // Far below the old server's 10 s lease; the figure itself is reported, not asserted.
  EXPECT_LT(*first - restarted, 5s);
  // With KEEP_LAST the writer never refused a write here (with KEEP_ALL: thousands).
  EXPECT_EQ(client.throttled_sends(), 0u);
  EXPECT_EQ(burst_done.load(), kBurst);  // every call of the burst completed (timed out), none lost
}

}  // namespace
}  // namespace framegraph
