// The status page's data: frames in tree order, rates from the cached history, the Graphviz text
// (capped, static frames marked, independent of stamps) and /status.json.
#include "framegraph/core/str_cat.h"
#include "framegraph/server/status_page.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

namespace framegraph::server {
namespace {

core::FrameInfo Frame(std::string name, std::string parent, bool is_static = false, double oldest_s = 0,
                      double latest_s = 0, std::size_t samples = 1) {
  core::FrameInfo f;
  f.name = std::move(name);
  f.parent = std::move(parent);
  f.is_static = is_static;
  f.oldest_stamp = core::FromSeconds(oldest_s);
  f.latest_stamp = core::FromSeconds(latest_s);
  f.sample_count = samples;
  return f;
}

/// The demo robot: map -> odom (static) -> base_link (50 Hz) -> {laser, camera} (static).
std::vector<core::FrameInfo> Demo(double now_s = 100) {
  // As FrameGraph::Frames() lists them: frames with data, by name (map has none: it is a root).
  return {Frame("base_link", "odom", false, now_s - 10, now_s, 501), Frame("camera", "base_link", true),
          Frame("laser", "base_link", true), Frame("odom", "map", true)};
}

std::vector<std::string> Names(const std::vector<StatusFrame>& frames) {
  std::vector<std::string> out;
  for (const auto& f : frames) out.push_back(f.info.name);
  return out;
}

TEST(StatusPageTest, TreeOrderIsDepthFirstFromTheRoots) {
  const std::vector<StatusFrame> ordered = TreeOrder(Demo());
  EXPECT_EQ(Names(ordered), (std::vector<std::string>{"map", "odom", "base_link", "camera", "laser"}));
  EXPECT_FALSE(ordered[0].has_data) << "map only appears as a parent";
  EXPECT_EQ(ordered[0].depth, 0);
  EXPECT_EQ(ordered[2].depth, 2);
  EXPECT_EQ(ordered[4].depth, 3);
  EXPECT_TRUE(ordered[4].has_data);
}

TEST(StatusPageTest, TreeOrderKeepsFramesOnACycleAndDeepChains) {
  // A listing taken while a re-parenting raced can show a cycle; nothing may be lost or looped.
  std::vector<core::FrameInfo> frames = {Frame("a", "b"), Frame("b", "a"), Frame("c", "")};
  EXPECT_EQ(TreeOrder(frames).size(), 3u);
  std::vector<core::FrameInfo> chain;
  for (int i = 1; i <= 20000; ++i) chain.push_back(Frame(framegraph::core::StrCat("f", std::to_string(i)), framegraph::core::StrCat("f", std::to_string(i - 1))));
  const std::vector<StatusFrame> ordered = TreeOrder(chain);
  ASSERT_EQ(ordered.size(), 20001u);
  EXPECT_EQ(ordered.back().depth, 20000);
}

TEST(StatusPageTest, RateFromTheCachedHistory) {
  EXPECT_NEAR(*RateHz(Frame("b", "o", false, 90, 100, 501)), 50.0, 1e-9);
  EXPECT_FALSE(RateHz(Frame("l", "b", true, 0, 0, 1)).has_value());
  EXPECT_FALSE(RateHz(Frame("b", "o", false, 100, 100, 1)).has_value());
}

TEST(StatusPageTest, DotMarksStaticFramesAndDependsOnShapeOnly) {
  const std::string dot = StatusDot(TreeOrder(Demo(100)), 300);
  EXPECT_NE(dot.find(R"("laser" [shape=box)"), std::string::npos) << dot;
  EXPECT_NE(dot.find(R"("base_link" [shape=ellipse)"), std::string::npos) << dot;
  EXPECT_NE(dot.find(R"("odom" -> "base_link";)"), std::string::npos) << dot;
  EXPECT_NE(dot.find(R"("base_link" -> "laser" [style=dashed];)"), std::string::npos) << dot;
  EXPECT_EQ(dot.find("showing"), std::string::npos);
  // New samples (later stamps, more of them) leave the text, and so the cached SVG, alone.
  EXPECT_EQ(StatusDot(TreeOrder(Demo(250)), 300), dot);
  EXPECT_EQ(GraphVersion(StatusDot(TreeOrder(Demo(250)), 300)), GraphVersion(dot));
  // A new frame changes it.
  std::vector<core::FrameInfo> more = Demo();
  more.push_back(Frame("imu", "base_link", true));
  EXPECT_NE(GraphVersion(StatusDot(TreeOrder(more), 300)), GraphVersion(dot));
}

TEST(StatusPageTest, DotIsCappedAndEscapesNames) {
  std::vector<core::FrameInfo> frames;
  for (int i = 0; i < 50; ++i) frames.push_back(Frame(framegraph::core::StrCat("s", std::to_string(i)), "root", true));
  frames.push_back(Frame("x<y>&\"q\"", "root", true));
  const std::string dot = StatusDot(TreeOrder(frames), 10);
  EXPECT_NE(dot.find(R"(label="showing 10 of 52 frames")"), std::string::npos);
  std::size_t nodes = 0;
  for (std::size_t at = dot.find("[shape="); at != std::string::npos; at = dot.find("[shape=", at + 1)) ++nodes;
  EXPECT_EQ(nodes, 10u);
  const std::string all = StatusDot(TreeOrder(frames), 100);
  EXPECT_NE(all.find(R"("x<y>&\"q\"" [shape=box)"), std::string::npos) << "the node id is a DOT string";
  EXPECT_NE(all.find("<B>x&lt;y&gt;&amp;&quot;q&quot;</B>"), std::string::npos) << "the label is HTML-escaped";
}

TEST(StatusPageTest, JsonListsFramesWithParentRateAndAge) {
  StatusHeader header;
  header.server_id = "0110abcd";
  header.domain = 3;
  header.clients = 2;
  const std::vector<StatusFrame> ordered = TreeOrder(Demo(100));
  const std::string text = StatusJson(header, ordered, core::FromSeconds(100.25), 5000, "v1", 300);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["server_id"], "0110abcd");
  EXPECT_EQ(j["domain"], 3);
  EXPECT_EQ(j["graph_version"], "v1");
  EXPECT_EQ(j["frames_total"], 5);
  EXPECT_FALSE(j["drawing_capped"]);
  ASSERT_EQ(j["frames"].size(), 5u);
  const nlohmann::json& base = j["frames"][2];
  EXPECT_EQ(base["name"], "base_link");
  EXPECT_EQ(base["parent"], "odom");
  EXPECT_FALSE(base["static"]);
  EXPECT_NEAR(base["rate_hz"].get<double>(), 50.0, 1e-9);
  EXPECT_NEAR(base["age_s"].get<double>(), 0.25, 1e-9);
  const nlohmann::json& laser = j["frames"][4];
  EXPECT_EQ(laser["name"], "laser");
  EXPECT_TRUE(laser["static"]);
  EXPECT_TRUE(laser["age_s"].is_null());
  EXPECT_FALSE(j["frames"][0]["has_data"]);

  const nlohmann::json capped = nlohmann::json::parse(StatusJson(header, ordered, core::FromSeconds(100), 2, "v", 1));
  EXPECT_EQ(capped["frames"].size(), 2u);
  EXPECT_EQ(capped["frames_listed"], 2);
  EXPECT_EQ(capped["frames_total"], 5);
  EXPECT_TRUE(capped["drawing_capped"]);
}

TEST(StatusPageTest, PageIsSelfContained) {
  const std::string_view page = StatusPageHtml();
  EXPECT_NE(page.find("<!DOCTYPE html>"), std::string_view::npos);
  // No external asset: nothing is loaded from another origin (or from anywhere but our endpoints).
  for (const char* absent : {"http://", "https://", "src=", "<link", "@import", "url("}) {
    EXPECT_EQ(page.find(absent), std::string_view::npos) << absent;
  }
  EXPECT_NE(page.find("fetch(\"status.json\""), std::string_view::npos);
  EXPECT_NE(page.find("\"graph.svg?v=\""), std::string_view::npos);
  // Server strings are written as text, never parsed as markup.
  EXPECT_EQ(page.find("innerHTML"), std::string_view::npos);
}

}  // namespace
}  // namespace framegraph::server
