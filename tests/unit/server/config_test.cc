// Config loading through protobuf's JSON mapping: the shipped example loads, and unknown fields or
// bad values stop start-up with a message naming them.
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framegraph/core/str_cat.h"
#include "framegraph/server/config.h"

namespace framegraph::server {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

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

// Each message names the field and says what is wrong with it. Every assertion looks for that
// pair, not for a word every message holds ("config"), so a message that names the wrong field or
// drops the complaint fails here. Protobuf's JSON parser writes the first four; ParseConfig the rest.
TEST(ConfigTest, ErrorsNameTheField) {
  EXPECT_THAT(ErrorOf(R"({"domainIdd": 3})"), HasSubstr("domainIdd: Cannot find field"));
  EXPECT_THAT(ErrorOf(R"({"cacheTimeS": "ten"})"), HasSubstr("(cache_time_s): invalid value \"ten\""));
  EXPECT_THAT(ErrorOf(R"({"logLevel": "LOUD"})"), HasSubstr("(log_level): invalid value \"LOUD\""));
  EXPECT_THAT(ErrorOf("not json"), StartsWith("config: "));
  EXPECT_THAT(ErrorOf("not json"), HasSubstr("Unexpected token"));
  EXPECT_THAT(ErrorOf(R"({"cacheTimeS": -1})"), HasSubstr("cache_time_s must be in [1e-09, 3.1536e+07] s, got -1"));
  EXPECT_THAT(ErrorOf(R"({"frameExpiryS": -1})"), HasSubstr("frame_expiry_s must be in [0, 3.1536e+07] s, got -1"));
  EXPECT_THAT(ErrorOf(R"({"domainId": 233})"), HasSubstr("domain_id must be <= 232"));
  EXPECT_THAT(ErrorOf(R"({"requestDispatch": "threads"})"),
              HasSubstr("request_dispatch must be \"listener\" (\"waitset\" was removed), got \"threads\""));
  const std::string bad_parent = ErrorOf(R"({"staticTransforms": [{"parent": "/a", "child": "b"}]})");
  EXPECT_THAT(bad_parent, HasSubstr("static_transforms[0].parent: "));
  EXPECT_THAT(bad_parent, HasSubstr("\"/a\""));
  EXPECT_THAT(ErrorOf(R"({"staticTransforms": [{"parent": "a", "child": "b", "translation": {"y": "NaN"}}]})"),
              HasSubstr("static_transforms[0].translation.y must be finite"));
  EXPECT_THAT(ErrorOf(R"({"poseStreams": [{"name": "s", "target": "a", "source": "b", "rateHz": -2}]})"),
              HasSubstr("pose_streams[0].rate_hz must be in [0, 1000]"));
  EXPECT_THAT(ErrorOf(R"({"poseStreams": [{"name": "", "target": "a", "source": "b"}]})"),
              HasSubstr("pose_streams[0].name must not be empty"));
  EXPECT_THAT(ErrorOf(R"({"poseStreams": [{"name": "s", "target": "a", "source": "b"},
                                         {"name": "s", "target": "a", "source": "c"}]})"),
              HasSubstr("pose_streams[1].name 's' is used twice"));
}

// authorization.mutatingSubjects: every subject must be one the server can recognise (parsed as
// RFC 2253, as transport/authenticated_subject.h hashes it), listed once, and the list bounded.
TEST(ConfigTest, MutatingSubjectsAreChecked) {
  const config::ServerConfig ok =
      ParseConfig(R"({"authorization": {"mutatingSubjects": ["CN=admin,O=framegraph", "CN=ops,OU=robots,O=acme"]}})");
  EXPECT_EQ(ok.authorization().mutating_subjects_size(), 2);
  EXPECT_THAT(ErrorOf(R"({"authorization": {"mutatingSubjects": ["admin"]}})"),
              HasSubstr("authorization.mutating_subjects[0]: subject 'admin': "));
  EXPECT_THAT(ErrorOf(R"({"authorization": {"mutatingSubjects": ["CN=a", "CN=a+OU=b,O=c"]}})"),
              HasSubstr("authorization.mutating_subjects[1]: subject 'CN=a+OU=b,O=c': multi-valued RDNs"));
  EXPECT_THAT(ErrorOf(R"({"authorization": {"mutatingSubjects": ["NOTATYPE=x,O=y"]}})"),
              HasSubstr("unknown attribute type 'NOTATYPE'"));
  EXPECT_THAT(ErrorOf(R"({"authorization": {"mutatingSubjects": [""]}})"),
              HasSubstr("authorization.mutating_subjects[0] must not be empty"));
  EXPECT_THAT(ErrorOf(R"({"authorization": {"mutatingSubjects": ["CN=a,O=b", "CN=a,O=b"]}})"),
              HasSubstr("authorization.mutating_subjects[1] 'CN=a,O=b' is listed twice"));
  std::string many = R"({"authorization": {"mutatingSubjects": [)";
  for (int i = 0; i < 257; ++i) many += framegraph::core::StrCat(i == 0 ? "" : ",", "\"CN=u", std::to_string(i), "\"");
  many += "]}}";
  EXPECT_THAT(ErrorOf(many), HasSubstr("authorization.mutating_subjects holds 257 subjects, more than 256"));
  EXPECT_THAT(ErrorOf(R"({"authorization": {"mutatingSubject": []}})"), HasSubstr("Cannot find field"));
}

TEST(ConfigTest, AnUnreadableFileIsNamed) {
  try {
    LoadConfigFile("/nonexistent/framegraphd.json");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot read '/nonexistent/framegraphd.json'"));
  }
}

}  // namespace
}  // namespace framegraph::server
