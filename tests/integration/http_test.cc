// framegraphd's HTTP endpoint (--http): /metrics in the Prometheus format (checked by Debian's
// promtool) whose counters move exactly with the traffic sent, /healthz and /readyz, the status
// page's data, a Graphviz that is missing or hangs, and bad addresses that stop start-up. Real
// framegraphd processes, each on its own claimed DDS domain and a loopback port picked free.
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "framegraph/testing/http_get.h"
#include "framegraph/testing/metric_value.h"
#include "framegraph/testing/test_domain.h"
#include "framegraph/testing/server_process.h"

namespace framegraph {
namespace {

using client::Broadcaster;
using client::Client;
using client::ClientOptions;

using namespace std::chrono_literals;
using testing::FreeLoopbackPort;
using testing::HttpGet;
using testing::HttpGetUntil;
using testing::HttpReply;
using testing::ServerProcess;
using testing::TestDomain;

ClientOptions Options(int domain) {
  ClientOptions o;
  o.domain_id = domain;
  return o;
}

std::string Http(int port) { return "127.0.0.1:" + std::to_string(port); }

double Metric(int port, const std::string& series) {
  const HttpReply r = HttpGet(port, "/metrics");
  EXPECT_EQ(r.status, 200) << r.error;
  return testing::MetricValue(r.body, series);
}

/// Runs `command` (through sh, stderr folded into stdout); its exit status and output.
int RunShell(const std::string& command, std::string* out) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) *out += buf;
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A file of the test's own in GoogleTest's temporary folder.
std::string TempFile(const std::string& name, const std::string& text, bool executable = false) {
  const std::string path = ::testing::TempDir() + "/fg_http_" + std::to_string(getpid()) + "_" + name;
  std::ofstream(path) << text;
  if (executable) ::chmod(path.c_str(), 0755);
  return path;
}

/// framegraphd's child processes right now (Graphviz runs), from /proc.
std::vector<std::string> ChildrenOf(pid_t pid) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream in(task.path() / "children");
    for (std::string child; in >> child;) out.push_back(child);
  }
  return out;
}

// The server records a request's counters and handling time just after it writes the reply, so a
// client can read /metrics a moment before its last request is counted: read until `name` shows
// `expected` (or 5 s pass) and return what it last showed.
double MetricOnceItReaches(int port, const std::string& name, double expected) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  double value = Metric(port, name);
  while (value != expected && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
    value = Metric(port, name);
  }
  return value;
}

// A counter that has stopped moving (the requests before it are all counted).
double SettledMetric(int port, const std::string& name) {
  double last = Metric(port, name);
  for (int i = 0; i < 50; ++i) {
    std::this_thread::sleep_for(100ms);
    const double now = Metric(port, name);
    if (now == last) return now;
    last = now;
  }
  return last;
}

TEST(HttpTest, RequestCountersRiseByExactlyTheRequestsSent) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  ServerProcess server(TestDomain(), {"--no-ros2", "--http", Http(port)});
  ASSERT_EQ(HttpGetUntil(port, "/readyz", 200, 10s).status, 200);
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_TRUE(client.Set("world", "base", core::kTimeZero, core::RigidTransform(), true, 2s).ok());

  const std::string ok = R"(framegraph_requests_total{op="lookup",code="ok"})";
  const std::string unknown = R"(framegraph_requests_total{op="lookup",code="LOOKUP"})";
  const std::string converts = R"(framegraph_requests_total{op="convert",code="ok"})";
  const std::string handled = "framegraph_request_duration_seconds_count";
  const double handled0 = SettledMetric(port, handled);  // the pings and the set above, all counted
  const double ok0 = Metric(port, ok);
  const double unknown0 = Metric(port, unknown);
  ASSERT_GE(ok0, 0) << "the series is written from the start";
  ASSERT_GE(unknown0, 0);

  constexpr int kLookups = 137;
  constexpr int kUnknown = 11;
  for (int i = 0; i < kLookups; ++i) ASSERT_TRUE(client.Lookup("world", "base", core::kTimeZero, 2s).ok());
  for (int i = 0; i < kUnknown; ++i) ASSERT_FALSE(client.Lookup("world", "nowhere", core::kTimeZero, 2s).ok());
  // One request of five ops counts five results and one handling time.
  std::vector<core::Request> batch(3, core::Request(core::LookupRequest{{"world", "base", core::kTimeZero, {}}}));
  batch.push_back(core::Request(core::ConvertRequest{}));
  batch.push_back(core::Request(core::ConvertRequest{}));
  ASSERT_EQ(client.Batch(batch, 2s).size(), 5u);

  EXPECT_EQ(MetricOnceItReaches(port, ok, ok0 + kLookups + 3) - ok0, kLookups + 3);
  EXPECT_EQ(MetricOnceItReaches(port, unknown, unknown0 + kUnknown) - unknown0, kUnknown);
  EXPECT_EQ(MetricOnceItReaches(port, converts, 2), 2);
  EXPECT_EQ(MetricOnceItReaches(port, handled, handled0 + kLookups + kUnknown + 1) - handled0, kLookups + kUnknown + 1);
  // And no more than that: nothing else arrives later.
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(Metric(port, ok) - ok0, kLookups + 3);
  EXPECT_EQ(Metric(port, handled) - handled0, kLookups + kUnknown + 1);
  EXPECT_GE(Metric(port, "framegraph_clients"), 1);
  EXPECT_EQ(server.Stop(), 0);
}

TEST(HttpTest, IngestCountsTransformsAndDropsByReason) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  ServerProcess server(TestDomain(), {"--no-ros2", "--http", Http(port)});
  ASSERT_EQ(HttpGetUntil(port, "/readyz", 200, 10s).status, 200);
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  Broadcaster broadcaster(client, "http_test");
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!broadcaster.Matched() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(broadcaster.Matched());

  const auto now = std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
  for (int i = 0; i < 20; ++i) {
    broadcaster.SendTransform("odom", "base_link", now + std::chrono::milliseconds(10 * i), core::RigidTransform());
  }
  broadcaster.SendTransform("odom", "base_link", now + 1h, core::RigidTransform());  // far in the future
  broadcaster.SendTransform("odom", "odom", now, core::RigidTransform());           // its own parent
  const auto until = std::chrono::steady_clock::now() + 10s;
  std::string text;
  while (std::chrono::steady_clock::now() < until) {
    text = HttpGet(port, "/metrics").body;
    if (testing::MetricValue(text, "framegraph_transforms_ingested_total") >= 20 &&
        testing::MetricValue(text, R"(framegraph_transforms_dropped_total{reason="invalid"})") >= 1) {
      break;
    }
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(testing::MetricValue(text, "framegraph_transforms_ingested_total"), 20) << text;
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_transforms_dropped_total{reason="future"})"), 1);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_transforms_dropped_total{reason="invalid"})"), 1);
  EXPECT_EQ(testing::MetricValue(text, R"(framegraph_transforms_dropped_total{reason="oversize"})"), 0);
  EXPECT_EQ(testing::MetricValue(text, "framegraph_frames"), 1) << "base_link (odom is a root, with no data of its own)";
}

TEST(HttpTest, MetricsPassPromtool) {
  if (std::system("command -v promtool >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "promtool not installed (Debian package prometheus; scripts/setup.sh installs it)";
  }
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  ServerProcess server(TestDomain(), {"--no-ros2", "--http", Http(port)});
  ASSERT_EQ(HttpGetUntil(port, "/readyz", 200, 10s).status, 200);
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  (void)client.Lookup("a", "b", core::kTimeZero, 2s);  // an error result, a histogram observation
  const HttpReply metrics = HttpGet(port, "/metrics");
  ASSERT_EQ(metrics.status, 200);
  EXPECT_EQ(metrics.content_type, "text/plain; version=0.0.4; charset=utf-8");
  const std::string file = TempFile("metrics.txt", metrics.body);
  std::string out;
  EXPECT_EQ(RunShell("promtool check metrics < " + file, &out), 0) << out;
  // And promtool does reject what breaks the format (a sample of a family typed twice).
  const std::string bad = TempFile("bad.txt", metrics.body + "# TYPE framegraph_frames counter\nframegraph_frames 1\n");
  std::string bad_out;
  EXPECT_NE(RunShell("promtool check metrics < " + bad, &bad_out), 0) << bad_out;
  EXPECT_NE(testing::MetricValue(metrics.body, R"(framegraph_requests_total{op="lookup",code="LOOKUP"})"), -1);
  EXPECT_NE(metrics.body.find("framegraph_server_info{server_id=\""), std::string::npos);
  EXPECT_NE(metrics.body.find("domain=\"" + std::to_string(TestDomain()) + "\""), std::string::npos);
}

TEST(HttpTest, HealthAndReadinessAnswer) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  ServerProcess server(TestDomain(), {"--no-ros2", "--http", Http(port)});
  const HttpReply ready = HttpGetUntil(port, "/readyz", 200, 10s);
  EXPECT_EQ(ready.status, 200) << ready.error;
  EXPECT_EQ(ready.body.rfind("ready: server ", 0), 0u) << ready.body;
  EXPECT_NE(ready.body.find("DDS domain " + std::to_string(TestDomain())), std::string::npos) << ready.body;
  const HttpReply health = HttpGet(port, "/healthz");
  EXPECT_EQ(health.status, 200);
  EXPECT_EQ(health.body.rfind("ok", 0), 0u) << health.body;
  EXPECT_NE(health.body.find("scheduler: last ran"), std::string::npos) << health.body;
  EXPECT_NE(health.body.find("reply channel: last ran"), std::string::npos) << health.body;
  EXPECT_EQ(HttpGet(port, "/nope").status, 404);
  // Stopped: nothing listens any more, and it stopped cleanly.
  EXPECT_EQ(server.Stop(), 0);
  EXPECT_EQ(HttpGet(port, "/healthz").status, 0);
}

TEST(HttpTest, StatusPageDataAndDrawing) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  ServerProcess server(TestDomain(), {"--no-ros2", "--http", Http(port)});
  ASSERT_EQ(HttpGetUntil(port, "/readyz", 200, 10s).status, 200);
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_TRUE(client.Set("map", "odom", core::kTimeZero, core::RigidTransform(), true, 2s).ok());
  const auto now = std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
  ASSERT_TRUE(client.Set("odom", "base_link", now - 100ms, core::RigidTransform(), false, 2s).ok());
  ASSERT_TRUE(client.Set("odom", "base_link", now, core::RigidTransform(), false, 2s).ok());

  const HttpReply page = HttpGet(port, "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_EQ(page.content_type, "text/html; charset=utf-8");
  EXPECT_NE(page.body.find("<title>framegraph status</title>"), std::string::npos);
  const HttpReply json = HttpGet(port, "/status.json");
  EXPECT_EQ(json.status, 200);
  EXPECT_NE(json.body.find(R"("name":"base_link","parent":"odom")"), std::string::npos) << json.body;
  EXPECT_NE(json.body.find(R"("rate_hz":10.0)"), std::string::npos) << "two samples 0.1 s apart: " << json.body;
  if (std::system("command -v dot >/dev/null 2>&1") == 0) {
    const HttpReply svg = HttpGet(port, "/graph.svg");
    EXPECT_EQ(svg.status, 200) << svg.body;
    EXPECT_EQ(svg.content_type, "image/svg+xml");
    for (const char* frame : {"map", "odom", "base_link"}) {
      EXPECT_NE(svg.body.find(std::string("<title>") + frame + "</title>"), std::string::npos) << frame;
    }
  }
}

TEST(HttpTest, AMissingOrHangingGraphvizNeitherHangsNorLeaks) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  const std::string slow_dot = TempFile("slow-dot", "#!/bin/sh\nexec sleep 60\n", true);
  const std::string config = TempFile("slow.json", R"({"http": {"listen": ")" + Http(port) +
                                                       R"(", "graphvizDot": ")" + slow_dot + R"("}})");
  ServerProcess server(TestDomain(), {"--no-ros2", "--config", config});
  ASSERT_EQ(HttpGetUntil(port, "/readyz", 200, 10s).status, 200);
  Client client(Options(TestDomain()));
  ASSERT_TRUE(client.WaitForServer(10s));
  ASSERT_TRUE(client.Set("map", "odom", core::kTimeZero, core::RigidTransform(), true, 2s).ok());

  // While one request waits for the hanging dot, the server answers everything else.
  std::thread drawing([&] {
    const auto t0 = std::chrono::steady_clock::now();
    const HttpReply svg = HttpGet(port, "/graph.svg");
    EXPECT_EQ(svg.status, 504) << svg.body;
    EXPECT_NE(svg.body.find("took longer than"), std::string::npos) << svg.body;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  });
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(ChildrenOf(server.pid()).size(), 1u) << "the hanging dot runs";
  EXPECT_EQ(HttpGet(port, "/healthz").status, 200);
  EXPECT_EQ(HttpGet(port, "/status.json").status, 200);
  EXPECT_TRUE(client.Lookup("map", "odom", core::kTimeZero, 2s).ok());
  drawing.join();
  EXPECT_TRUE(ChildrenOf(server.pid()).empty()) << "the killed dot was reaped";
  EXPECT_EQ(server.Stop(), 0);

  // No dot at all: an immediate 503 that says what to install; the rest of the page works.
  const int port2 = FreeLoopbackPort();
  const std::string config2 = TempFile("nodot.json", R"({"http": {"listen": ")" + Http(port2) +
                                                         R"(", "graphvizDot": "/nonexistent/dot"}})");
  ServerProcess server2(TestDomain(), {"--no-ros2", "--config", config2});
  ASSERT_EQ(HttpGetUntil(port2, "/readyz", 200, 10s).status, 200);
  const auto t0 = std::chrono::steady_clock::now();
  const HttpReply svg = HttpGet(port2, "/graph.svg");
  EXPECT_EQ(svg.status, 503);
  EXPECT_NE(svg.body.find("install the graphviz package"), std::string::npos) << svg.body;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  EXPECT_EQ(HttpGet(port2, "/status.json").status, 200);
}

/// Runs framegraphd with `args` (expected to fail at start-up); its exit status and output.
int StartFails(const std::string& args, std::string* out) {
  return RunShell("timeout 20 " FRAMEGRAPHD_PATH " --domain " + std::to_string(TestDomain()) + " --no-ros2 " + args, out);
}

TEST(HttpTest, BadAddressesStopStartUp) {
  struct Case {
    std::string args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"--http localhost:9464", "'localhost' is not a numeric IPv4 address"},
      {"--http :9464", "127.0.0.1:9464 (loopback only)"},
      {"--http 127.0.0.1:99999", "1-65535"},
      {"--http '[::1]:9464'", "IPv6"},
      {"--http ''", "--http is empty"},
  };
  for (const Case& c : cases) {
    std::string out;
    EXPECT_EQ(StartFails(c.args, &out), 1) << c.args << ": " << out;
    EXPECT_NE(out.find(c.says), std::string::npos) << c.args << ": " << out;
  }
  std::string out;
  const std::string config = TempFile("bad.json", R"({"http": {"listen": "example.org:80"}})");
  EXPECT_EQ(StartFails("--config " + config, &out), 1) << out;
  EXPECT_NE(out.find("http.listen"), std::string::npos) << out;
}

TEST(HttpTest, APortInUseStopsStartUp) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  ServerProcess first(TestDomain(), {"--no-ros2", "--http", Http(port)});
  ASSERT_EQ(HttpGetUntil(port, "/readyz", 200, 10s).status, 200);
  std::string out;
  // Another domain: the second server fails on the port alone.
  EXPECT_EQ(RunShell("timeout 20 " FRAMEGRAPHD_PATH " --domain " + std::to_string(TestDomain(1)) +
                    " --no-ros2 --http " + Http(port),
                &out),
            1)
      << out;
  EXPECT_NE(out.find("cannot listen on " + Http(port)), std::string::npos) << out;
  EXPECT_EQ(HttpGet(port, "/healthz").status, 200) << "the first server is untouched";
}

}  // namespace
}  // namespace framegraph
