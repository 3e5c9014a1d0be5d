#pragma once

// A framegraphd replica with its HTTP endpoint on a free loopback port, for tests that must read a
// replica's state without sending it a DDS request (a request would move a client's calls):
// its id (/readyz), its frames (/status.json) and its request count (/metrics). Targets including
// this link Civetweb::civetweb (http_get.h).
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "framegraph/testing/http_get.h"
#include "framegraph/testing/server_process.h"
#include "framegraph/testing/test_domain.h"

namespace framegraph::testing {

struct HttpReplica {
  HttpReplica()
      : port(FreeLoopbackPort()),
        process(std::make_unique<ServerProcess>(
            TestDomain(), std::vector<std::string>{"--no-ros2", "--http", "127.0.0.1:" + std::to_string(port)})) {}
  /// The replica's GUID prefix (24 hex digits, as Client::server() names it); "" if unreadable.
  std::string Id() const {
    const HttpReply r = HttpGet(port, "/readyz");
    const std::string key = "ready: server ";
    const auto at = r.body.find(key);
    return r.status == 200 && at != std::string::npos ? r.body.substr(at + key.size(), 24) : std::string();
  }
  /// Whether /status.json lists every frame in `names`.
  bool HasFrames(const std::vector<std::string>& names) const {
    const HttpReply r = HttpGet(port, "/status.json");
    if (r.status != 200) return false;
    return std::all_of(names.begin(), names.end(),
                       [&](const std::string& n) { return r.body.find("\"" + n + "\"") != std::string::npos; });
  }
  /// framegraph_requests_received_total from /metrics; -1 if unreadable.
  long Requests() const {
    const HttpReply r = HttpGet(port, "/metrics");
    const std::string key = "\nframegraph_requests_received_total ";
    const auto at = r.body.find(key);
    if (r.status != 200 || at == std::string::npos) return -1;
    return std::stol(r.body.substr(at + key.size()));
  }
  int port;
  std::unique_ptr<ServerProcess> process;
};

}  // namespace framegraph::testing
