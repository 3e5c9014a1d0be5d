// framegraph-service-bench: round-trip latency of a single client against framegraphd, to set
// beside `ddsperf ping`/`pong` on the same loopback config.
//   framegraph-service-bench --domain 60 --spawn --requests 20000 [--spin-us 100] [--async]
// Prints p50/p90/p99/max in µs for sequential lookups, and the first-reply time of fresh clients.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <cstdlib>
#include <cstring>

#include "../integration/server_process.h"
#include "framegraph/client/client.h"

namespace {

using Clock = std::chrono::steady_clock;

void Report(const char* what, std::vector<double>& us, double seconds) {
  std::sort(us.begin(), us.end());
  auto at = [&](double q) { return us[static_cast<std::size_t>(q * static_cast<double>(us.size() - 1))]; };
  std::printf("%-28s n=%zu p50=%.1f p90=%.1f p99=%.1f max=%.1f us  (%.0f req/s)\n", what, us.size(), at(0.5), at(0.9),
              at(0.99), us.back(), seconds > 0 ? static_cast<double>(us.size()) / seconds : 0.0);
}

}  // namespace

int main(int argc, char** argv) {
  int domain = 60;
  bool spawn = false;
  int requests = 20000;
  int spin_us = 100;
  int fresh = 20;
  std::string dispatch;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--spawn") {
      spawn = true;
    } else if (a == "--domain" && has_value) {
      domain = std::atoi(argv[++i]);
    } else if (a == "--requests" && has_value) {
      requests = std::atoi(argv[++i]);
    } else if (a == "--spin-us" && has_value) {
      spin_us = std::atoi(argv[++i]);
    } else if (a == "--dispatch" && has_value) {
      dispatch = argv[++i];
    } else if (a == "--fresh" && has_value) {
      fresh = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--domain N] [--spawn] [--requests K] [--spin-us US] [--fresh N] [--dispatch listener|waitset]\n", argv[0]);
      return 2;
    }
  }

  std::unique_ptr<framegraph::testing::ServerProcess> server;
  if (spawn) {
    std::vector<std::string> extra;
    if (!dispatch.empty()) extra = {"--dispatch", dispatch};
    server = std::make_unique<framegraph::testing::ServerProcess>(domain, extra);
  }

  framegraph::ClientOptions options;
  options.domain_id = domain;
  options.spin = std::chrono::microseconds(spin_us);
  framegraph::Client client(options);
  if (!client.WaitForServer(std::chrono::seconds(10))) {
    std::fputs("no server\n", stderr);
    return 1;
  }
  using framegraph::core::RigidTransform;
  using framegraph::core::Rotation;
  (void)client.Set("world", "odom", framegraph::core::kTimeZero, RigidTransform(Rotation(), {1, 0, 0}), true,
                   std::chrono::seconds(1));
  for (int i = 0; i < 100; ++i) {
    (void)client.Set("odom", "base", framegraph::core::FromSeconds(1 + i * 0.01),
                     RigidTransform(Rotation(), {i * 0.01, 0, 0}), false, std::chrono::seconds(1));
  }
  for (int i = 0; i < 1000; ++i) (void)client.Lookup("world", "base", framegraph::core::kTimeZero, std::chrono::seconds(1));

  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(requests));
  int errors = 0;
  const auto start = Clock::now();
  for (int i = 0; i < requests; ++i) {
    const auto t0 = Clock::now();
    auto r = client.Lookup("world", "base", framegraph::core::kTimeZero, std::chrono::seconds(1));
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    errors += r.ok() ? 0 : 1;
  }
  Report("lookup (sync)", us, std::chrono::duration<double>(Clock::now() - start).count());

  us.clear();
  const auto start_i = Clock::now();
  for (int i = 0; i < requests; ++i) {
    const auto t0 = Clock::now();
    auto r = client.Lookup("world", "base", framegraph::core::FromSeconds(1.005 + (i % 90) * 0.01), std::chrono::seconds(1));
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    errors += r.ok() ? 0 : 1;
  }
  Report("lookup interpolated (sync)", us, std::chrono::duration<double>(Clock::now() - start_i).count());
  if (errors != 0) std::printf("errors: %d\n", errors);

  if (fresh > 0) {
    std::vector<double> first;
    for (int i = 0; i < fresh; ++i) {
      const auto t0 = Clock::now();
      framegraph::Client c(options);
      auto r = c.Lookup("world", "base", framegraph::core::kTimeZero, std::chrono::seconds(5));
      first.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count() * 1000.0);
      if (!r.ok()) std::printf("fresh client %d failed: %s\n", i, r.error().message.c_str());
    }
    std::sort(first.begin(), first.end());
    std::printf("fresh client first reply   n=%zu p50=%.1f p95=%.1f max=%.1f ms\n", first.size(),
                first[first.size() / 2] / 1000.0, first[static_cast<std::size_t>(0.95 * static_cast<double>(first.size() - 1))] / 1000.0,
                first.back() / 1000.0);
  }
  return errors == 0 ? 0 : 1;
}
