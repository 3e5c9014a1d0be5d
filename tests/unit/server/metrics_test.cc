// The Prometheus side of the server: op kinds spelled as the contract spells them, results counted
// by op and code, the duration histogram's buckets, and the exposition text.
#include "framegraph/server/metrics.h"

#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "framegraph/testing/metric_value.h"

namespace framegraph::server {
namespace {

core::ServiceOp Lookup() { return core::Request(core::LookupRequest{}); }

TEST(MetricsTest, EveryOpKindIsNamedAsTheContractNamesIt) {
  const std::vector<core::ServiceOp> ops = {
      core::Request(core::SetRequest{}),
      core::Request(core::LookupRequest{}),
      core::Request(core::CanTransformRequest{}),
      core::Request(core::TransformPointRequest{}),
      core::Request(core::TransformPointRequest{{}, core::PoseInput{}}),
      core::Request(core::FramesRequest{}),
      core::Request(core::ConvertRequest{}),
      core::WaitOp{},
      core::GraphOp{},
      core::CreateStreamOp{},
      core::DeleteStreamOp{},
      core::StatsOp{},
      core::PingOp{},
      core::Request(core::ComposeRequest{}),
      core::Request(core::InverseRequest{}),
      core::Request(core::ApplyRequest{}),
      core::Request(core::SlerpRequest{}),
      core::Request(core::AngleRequest{}),
      core::Request(core::MeanRequest{}),
      core::Request(core::InterpolateRequest{}),
  };
  ASSERT_EQ(ops.size() + 1, kOpKinds);  // + unknown
  // Poses share their rotation counterpart's kind, as they share its op name.
  EXPECT_EQ(OpKindOf(core::Request(core::ComposePosesRequest{})), OpKindOf(core::Request(core::ComposeRequest{})));
  EXPECT_EQ(OpKindOf(core::Request(core::InversePoseRequest{})), OpKindOf(core::Request(core::InverseRequest{})));
  std::set<OpKind> kinds;
  std::set<std::string_view> names;
  for (const auto& op : ops) {
    const OpKind k = OpKindOf(op);
    ASSERT_LT(k, kUnknownOp);
    EXPECT_EQ(OpKindName(k), core::OpName(op)) << core::OpName(op);
    kinds.insert(k);
    names.insert(OpKindName(k));
  }
  EXPECT_EQ(kinds.size(), ops.size()) << "two ops share a kind";
  EXPECT_EQ(names.size(), ops.size());
  EXPECT_EQ(OpKindName(kUnknownOp), "unknown");
  EXPECT_EQ(OpKindName(OpKindOf(core::Request(core::TransformPointRequest{{}, core::PoseInput{}}))), "transform_pose");
}

TEST(MetricsTest, ResultCodesAreOkOrTheErrorCodesSpelling) {
  EXPECT_EQ(ResultCodeOf(core::ServiceResult(core::PongResult{})), 0u);
  EXPECT_EQ(ResultCodeName(0), "ok");
  std::set<std::string_view> names = {"ok"};
  for (core::ErrorCode code : {core::ErrorCode::kLookup, core::ErrorCode::kConnectivity, core::ErrorCode::kExtrapolation,
                               core::ErrorCode::kInvalidArgument, core::ErrorCode::kTimeout, core::ErrorCode::kParse}) {
    const core::ServiceResult r = core::Reply(core::Error{code, "x", core::ExtrapolationKind::kNone});
    const std::size_t c = ResultCodeOf(r);
    ASSERT_LT(c, kResultCodes);
    EXPECT_EQ(ResultCodeName(c), core::ToString(code));
    names.insert(ResultCodeName(c));
  }
  EXPECT_EQ(names.size(), kResultCodes);
}

TEST(MetricsTest, CountsResultsByOpAndCode) {
  RequestMetrics m;
  const OpKind lookup = OpKindOf(Lookup());
  m.CountResult(lookup, core::ServiceResult(core::Reply(core::LookupReply{})));
  m.CountResult(lookup, core::ServiceResult(core::Reply(core::LookupReply{})));
  m.CountResult(lookup, core::ServiceResult(core::Reply(core::InvalidArgument("no"))));
  m.CountResult(kUnknownOp, core::ServiceResult(core::Reply(core::Error{core::ErrorCode::kParse, "?", {}})));
  EXPECT_EQ(m.results(lookup, 0), 2u);
  EXPECT_EQ(m.results(lookup, 1 + static_cast<std::size_t>(core::ErrorCode::kInvalidArgument)), 1u);
  EXPECT_EQ(m.results(kUnknownOp, 1 + static_cast<std::size_t>(core::ErrorCode::kParse)), 1u);
  EXPECT_EQ(m.errors(), 2u);
}

TEST(MetricsTest, DurationBucketsIncludeTheirUpperBound) {
  RequestMetrics m;
  m.RecordDuration(std::chrono::nanoseconds(5'000));       // == first bound: first bucket
  m.RecordDuration(std::chrono::nanoseconds(5'001));       // second bucket
  m.RecordDuration(std::chrono::nanoseconds(-3));          // a clock step: counted as 0
  m.RecordDuration(std::chrono::seconds(100));             // past every bound: +Inf only
  EXPECT_EQ(m.bucket(0), 2u);
  EXPECT_EQ(m.bucket(1), 1u);
  EXPECT_EQ(m.bucket(RequestMetrics::kBucketBoundsNs.size()), 1u);
  EXPECT_EQ(m.duration_sum_ns(), 5'000u + 5'001u + 100'000'000'000u);
}

TEST(MetricsTest, ExpositionTextHasEveryFamilyWithHelpAndType) {
  RequestMetrics m;
  const OpKind lookup = OpKindOf(Lookup());
  for (int i = 0; i < 3; ++i) m.CountResult(lookup, core::ServiceResult(core::Reply(core::LookupReply{})));
  m.RecordDuration(std::chrono::microseconds(30));
  m.RecordDuration(std::chrono::milliseconds(3));
  MetricsGauges g;
  g.server_id = "0110aa:\"q\"\\";
  g.domain = 7;
  g.frames = 5;
  g.dropped_future = 2;
  g.requests_refused_by_channel = 1;
  g.requests_busy = 4;
  g.shm_bytes = 4096;
  g.shm_frames_refused = 3;
  g.shm_history_truncations = 11;
  const std::string text = PrometheusText(m, g);

  for (const char* family : {"framegraph_server_info", "framegraph_requests_total", "framegraph_request_duration_seconds",
                             "framegraph_transforms_ingested_total", "framegraph_transforms_dropped_total",
                             "framegraph_frames", "framegraph_clients", "framegraph_pose_streams",
                             "framegraph_parked_replies", "framegraph_pending_waits", "framegraph_queued_ops",
                             "framegraph_shm_segment_bytes", "framegraph_shm_frames_refused_total",
                             "framegraph_shm_history_truncated_total"}) {
    EXPECT_NE(text.find(std::string("# HELP ") + family + " "), std::string::npos) << family;
    EXPECT_NE(text.find(std::string("# TYPE ") + family + " "), std::string::npos) << family;
  }
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_requests_total{op="lookup",code="ok"})"), 3);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_requests_total{op="ping",code="TIMEOUT"})"), 0);  // zeros are written
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_requests_total{op="unknown",code="PARSE"})"), 0);
  // Cumulative buckets: 30 µs falls in le=5e-05; 3 ms in le=0.005.
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_request_duration_seconds_bucket{le="2e-05"})"), 0);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_request_duration_seconds_bucket{le="5e-05"})"), 1);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_request_duration_seconds_bucket{le="0.002"})"), 1);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_request_duration_seconds_bucket{le="0.005"})"), 2);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_request_duration_seconds_bucket{le="+Inf"})"), 2);
  EXPECT_EQ(testing::MetricValue(text, "framegraph_request_duration_seconds_count"), 2);
  EXPECT_NEAR(testing::MetricValue(text, "framegraph_request_duration_seconds_sum"), 0.00303, 1e-12);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_transforms_dropped_total{reason="future"})"), 2);
  EXPECT_EQ(testing::MetricValue(text, "framegraph_requests_refused_total"), 5);
  EXPECT_EQ(testing::MetricValue(text, "framegraph_frames"), 5);
  EXPECT_EQ(testing::MetricValue(text, "framegraph_shm_segment_bytes"), 4096);
  EXPECT_EQ(testing::MetricValue(text, "framegraph_shm_frames_refused_total"), 3);
  EXPECT_EQ(testing::MetricValue(text, "framegraph_shm_history_truncated_total"), 11);
  // Label values escaped as the format asks.
  EXPECT_NE(text.find(R"(framegraph_server_info{server_id="0110aa:\"q\"\\",domain="7",version=")"), std::string::npos)
      << text.substr(0, 400);
  EXPECT_EQ(text.back(), '\n');
}

}  // namespace
}  // namespace framegraph::server
