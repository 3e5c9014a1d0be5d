// The config's bounds: every value out of its range stops start-up with a message that names the
// field and the range (issue 11, defect 6: workerThreads 100000 aborted, cacheTimeS 1e300 kept
// only the latest sample, statsPeriodMs 0 silently became 10 ms), and the limits get defaults.
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "framegraph/server/config.h"
#include "framegraph/server/limits.h"

namespace framegraph::server {
namespace {

std::string ErrorOf(const std::string& json) {
  try {
    ParseConfig(json);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(LimitsConfigTest, OutOfRangeValuesNameTheFieldAndTheRange) {
  EXPECT_EQ(ErrorOf(R"({"workerThreads": 100000})"), "config: worker_threads must be in [1, 64], got 100000");
  EXPECT_EQ(ErrorOf(R"({"workerThreads": 0})"), "config: worker_threads must be in [1, 64], got 0");
  EXPECT_EQ(ErrorOf(R"({"cacheTimeS": 1e300})"), "config: cache_time_s must be in [1e-09, 3.1536e+07] s, got 1e+300");
  EXPECT_EQ(ErrorOf(R"({"statsPeriodMs": 0})"), "config: stats_period_ms must be in [100, 3600000], got 0");
  EXPECT_EQ(ErrorOf(R"({"frameExpiryS": -1})"), "config: frame_expiry_s must be in [0, 3.1536e+07] s, got -1");
  EXPECT_EQ(ErrorOf(R"({"workerNice": 20})"), "config: worker_nice must be in [0, 19], got 20");
  EXPECT_EQ(ErrorOf(R"({"limits": {"maxClients": 0}})"), "config: limits.max_clients must be in [1, 100000], got 0");
  EXPECT_EQ(ErrorOf(R"({"limits": {"maxReplyBytes": 10}})"),
            "config: limits.max_reply_bytes must be in [4096, 2147483648], got 10");
  EXPECT_EQ(ErrorOf(R"({"limits": {"futureStampToleranceS": -5}})"),
            "config: limits.future_stamp_tolerance_s must be in [0, 3.1536e+07] s, got -5");
  EXPECT_NE(ErrorOf(R"({"limits": {"maxFramez": 5}})").find("maxFramez"), std::string::npos);
}

TEST(LimitsConfigTest, DefaultsAndOverrides) {
  const ServerLimits d = LimitsFrom(ParseConfig("{}"));
  EXPECT_EQ(d.channel.max_clients, 4096u);
  EXPECT_EQ(d.dispatch.max_pending_waits, 65536u);
  EXPECT_EQ(d.dispatch.max_pending_waits_per_client, 1024u);
  EXPECT_EQ(d.work.max_ops_per_client, 16384u);
  EXPECT_EQ(d.work.threads, 1u);
  EXPECT_EQ(d.max_reply_bytes, 16u << 20);
  EXPECT_EQ(d.stats_period, std::chrono::milliseconds(1000));
  EXPECT_EQ(d.dispatch.future_stamp_tolerance, std::chrono::seconds(60));
  EXPECT_EQ(d.work.nice, 10);
  EXPECT_EQ(d.channel.decoder_nice, 10);

  const ServerLimits l = LimitsFrom(ParseConfig(
      R"({"workerThreads": 3, "workerNice": 17, "statsPeriodMs": 250, "limits": {"maxClients": 7, "maxPendingWaitsPerClient": 2,
          "maxQueuedOpsPerClient": 100, "maxReplyBytes": 65536, "futureStampToleranceS": 0}})"));
  EXPECT_EQ(l.work.threads, 3u);
  EXPECT_EQ(l.work.nice, 17);
  EXPECT_EQ(l.channel.decoder_nice, 17);  // the decoder does queued work's first part
  EXPECT_EQ(l.stats_period, std::chrono::milliseconds(250));
  EXPECT_EQ(l.channel.max_clients, 7u);
  EXPECT_EQ(l.dispatch.max_pending_waits_per_client, 2u);
  EXPECT_EQ(l.work.max_ops_per_client, 100u);
  EXPECT_EQ(l.max_reply_bytes, 65536u);
  EXPECT_EQ(l.dispatch.future_stamp_tolerance, core::Duration::zero());
}

}  // namespace
}  // namespace framegraph::server
