// /healthz's verdict from the threads' heartbeats.
#include "framegraph/server/health.h"

#include <gtest/gtest.h>

namespace framegraph::server {
namespace {

using namespace std::chrono_literals;

TEST(HealthTest, HealthyWhileEveryThreadBeats) {
  const auto now = Heartbeat::Clock::now();
  const HealthReport r = JudgeHealth({{"scheduler", now - 1s}, {"reply channel", now - 50ms}}, now, 10s);
  EXPECT_TRUE(r.healthy);
  EXPECT_EQ(r.text.rfind("ok", 0), 0u) << r.text;
  EXPECT_NE(r.text.find("scheduler: last ran 1.000 s ago"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("reply channel: last ran 0.050 s ago"), std::string::npos) << r.text;
}

TEST(HealthTest, AThreadSilentTooLongMakesItUnhealthyAndIsNamed) {
  const auto now = Heartbeat::Clock::now();
  const HealthReport r = JudgeHealth({{"scheduler", now - 11s}, {"reply channel", now}}, now, 10s);
  EXPECT_FALSE(r.healthy);
  EXPECT_EQ(r.text.rfind("unhealthy", 0), 0u) << r.text;
  EXPECT_NE(r.text.find("scheduler: last ran 11.000 s ago (stuck"), std::string::npos) << r.text;
  EXPECT_EQ(r.text.find("reply channel: last ran 0.000 s ago (stuck"), std::string::npos) << r.text;
}

TEST(HealthTest, HeartbeatRecordsTheLastBeat) {
  Heartbeat beat;
  const auto t = Heartbeat::Clock::now() + 5s;
  beat.Beat(t);
  EXPECT_EQ(beat.last(), t);
}

}  // namespace
}  // namespace framegraph::server
