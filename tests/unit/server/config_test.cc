// Config loading through protobuf's JSON mapping: the shipped example loads, and unknown fields or
// bad values stop start-up with a message naming them.
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "framegraph/server/config.h"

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

TEST(ConfigTest, ShippedExampleLoads) {
  const config::ServerConfig cfg = LoadConfigFile(FRAMEGRAPH_SOURCE_DIR "/deploy/config/framegraphd.example.json");
  EXPECT_EQ(cfg.static_transforms_size(), 2);
  EXPECT_EQ(cfg.pose_streams_size(), 2);
  EXPECT_DOUBLE_EQ(cfg.cache_time_s(), 10);
  EXPECT_TRUE(cfg.ros2_interop());
}

TEST(ConfigTest, EmptyObjectGivesDefaults) {
  const config::ServerConfig cfg = ParseConfig("{}");
  EXPECT_FALSE(cfg.has_domain_id());
  EXPECT_FALSE(cfg.has_ros2_interop());
  EXPECT_EQ(cfg.static_transforms_size(), 0);
}

TEST(ConfigTest, ErrorsNameTheField) {
  EXPECT_NE(ErrorOf(R"({"domainIdd": 3})").find("domainIdd"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"cacheTimeS": "ten"})").find("cache_time_s"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"cacheTimeS": -1})").find("cache_time_s"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"logLevel": "LOUD"})").find("log_level"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"staticTransforms": [{"parent": "/a", "child": "b"}]})").find("static_transforms[0].parent"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"poseStreams": [{"name": "s", "target": "a", "source": "b", "rateHz": -2}]})")
                .find("pose_streams[0].rate_hz"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"poseStreams": [{"name": "s", "target": "a", "source": "b"},
                                         {"name": "s", "target": "a", "source": "c"}]})")
                .find("used twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf("not json").find("config"), std::string::npos);
}

}  // namespace
}  // namespace framegraph::server
