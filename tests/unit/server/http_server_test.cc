// HttpServer over civetweb on a loopback port of the test's choosing, and the listen-address rule.
#include "framegraph/server/http_server.h"

#include <atomic>
#include <stdexcept>

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

#include "framegraph/testing/http_get.h"

namespace framegraph::server {
namespace {

using testing::FreeLoopbackPort;
using testing::HttpGet;

std::string ErrorOf(const std::string& text) {
  try {
    ParseListenAddress(text, "--http");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::shared_ptr<spdlog::logger> NullLog() {
  return std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
}

TEST(ListenAddressTest, PortAloneIsLoopback) {
  const ListenAddress a = ParseListenAddress("9464");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 9464);
  EXPECT_EQ(a.ToString(), "127.0.0.1:9464");
  EXPECT_EQ(ParseListenAddress("0.0.0.0:80").ToString(), "0.0.0.0:80");
  EXPECT_EQ(ParseListenAddress("10.1.2.3:65535").ToString(), "10.1.2.3:65535");
}

TEST(ListenAddressTest, BadAddressesAreRefusedSayingWhatWouldDo) {
  EXPECT_NE(ErrorOf("").find("--http is empty"), std::string::npos);
  EXPECT_NE(ErrorOf(":9464").find("127.0.0.1:9464 (loopback only) or 0.0.0.0:9464"), std::string::npos) << ErrorOf(":9464");
  EXPECT_NE(ErrorOf("localhost:9464").find("'localhost' is not a numeric IPv4 address"), std::string::npos);
  EXPECT_NE(ErrorOf("[::1]:9464").find("IPv6"), std::string::npos);
  EXPECT_NE(ErrorOf("::1").find("IPv6"), std::string::npos);
  EXPECT_NE(ErrorOf("127.0.0.1:0").find("1-65535"), std::string::npos);
  EXPECT_NE(ErrorOf("127.0.0.1:65536").find("1-65535"), std::string::npos);
  EXPECT_NE(ErrorOf("127.0.0.1:94x").find("1-65535"), std::string::npos);
  EXPECT_NE(ErrorOf("127.0.0.1:").find("1-65535"), std::string::npos);
  EXPECT_NE(ErrorOf("300.0.0.1:80").find("not a numeric IPv4"), std::string::npos);
  EXPECT_NE(ErrorOf("-5").find("1-65535"), std::string::npos);
}

TEST(HttpServerTest, ServesRoutesAndRefusesTheRest) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  std::atomic<int> calls{0};
  std::map<std::string, HttpServer::Handler> routes;
  routes["/hello"] = [&] {
    ++calls;
    return HttpResponse{200, "text/plain; charset=utf-8", "hi\n"};
  };
  routes["/teapot"] = [] { return HttpResponse{418, "text/plain", "short and stout\n"}; };
  routes["/throws"] = []() -> HttpResponse { throw std::runtime_error("boom"); };
  HttpServer server({ListenAddress{"127.0.0.1", static_cast<std::uint16_t>(port)}}, routes, NullLog());

  const testing::HttpReply hello = HttpGet(port, "/hello");
  EXPECT_EQ(hello.status, 200) << hello.error;
  EXPECT_EQ(hello.body, "hi\n");
  EXPECT_EQ(hello.content_type, "text/plain; charset=utf-8");
  EXPECT_EQ(HttpGet(port, "/hello?x=1").body, "hi\n") << "the query string is not part of the path";
  EXPECT_EQ(HttpGet(port, "/teapot").status, 418);
  EXPECT_EQ(HttpGet(port, "/nothing-here").status, 404);
  EXPECT_EQ(HttpGet(port, "/throws").status, 500);
  EXPECT_EQ(HttpGet(port, "/hello", "POST").status, 405);
  const testing::HttpReply head = HttpGet(port, "/hello", "HEAD");
  EXPECT_EQ(head.status, 200);
  EXPECT_EQ(head.body, "");
  EXPECT_EQ(calls.load(), 3);
}

TEST(HttpServerTest, APortInUseStopsConstructionWithTheReason) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  HttpServer first({ListenAddress{"127.0.0.1", static_cast<std::uint16_t>(port)}}, {}, NullLog());
  try {
    HttpServer second({ListenAddress{"127.0.0.1", static_cast<std::uint16_t>(port)}}, {}, NullLog());
    FAIL() << "two servers on one port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1:" + std::to_string(port)), std::string::npos)
        << e.what();
  }
}

TEST(HttpServerTest, StopsServingWhenDestroyed) {
  const int port = FreeLoopbackPort();
  ASSERT_GT(port, 0);
  {
    HttpServer server({ListenAddress{"127.0.0.1", static_cast<std::uint16_t>(port)}},
                      {{"/x", [] { return HttpResponse{}; }}}, NullLog());
    EXPECT_EQ(HttpGet(port, "/x").status, 200);
  }
  EXPECT_EQ(HttpGet(port, "/x").status, 0);
}

}  // namespace
}  // namespace framegraph::server
