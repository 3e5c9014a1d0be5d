// framegraph-service-bench: round-trip latency of a single client against framegraphd, beside
// `ddsperf ping`/`pong` on the same loopback config in the same run.
//   framegraph-service-bench --domain 60 --spawn --requests 20000 [--spin-us 100] [--ddsperf 5]
// Prints p50/p90/p99/max in µs for sequential lookups, and the first-reply time of fresh clients.
// With --ddsperf S it first runs ddsperf for S seconds (domain + 1) and prints the ratios.
//
// ddsperf prints *half* the round trip as its latency (ddsperf.c: `(tnow - source_timestamp) / 2`
// in process_pong), so its round trip is twice what it prints. Its round trips per second confirm
// it: one ping outstanding at ~31k round trips/s is a ~32 µs cycle, while it prints p50 ~15 µs.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <cstdlib>
#include <cstring>
#include <regex>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "framegraph/testing/server_process.h"
#include "framegraph/client/client.h"
#include "framegraph/transport/domain.h"

namespace {

using Clock = std::chrono::steady_clock;

void Report(const char* what, std::vector<double>& us, double seconds) {
  std::sort(us.begin(), us.end());
  auto at = [&](double q) { return us[static_cast<std::size_t>(q * static_cast<double>(us.size() - 1))]; };
  std::printf("%-28s n=%zu p50=%.1f p90=%.1f p99=%.1f max=%.1f us  (%.0f req/s)\n", what, us.size(), at(0.5), at(0.9),
              at(0.99), us.back(), seconds > 0 ? static_cast<double>(us.size()) / seconds : 0.0);
}

struct Percentiles {
  double p50 = 0, p90 = 0, p99 = 0;
};

Percentiles Of(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  auto at = [&](double q) { return us[static_cast<std::size_t>(q * static_cast<double>(us.size() - 1))]; };
  return {at(0.5), at(0.9), at(0.99)};
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// ddsperf's round trip: `ddsperf pong` and `ddsperf ping` for `seconds` on `domain`, each printed
// one-second interval's percentiles doubled (see the file comment), median over the intervals
// after the first (which includes discovery). Returns false if ddsperf could not be run.
bool RunDdsperf(int domain, int seconds, Percentiles* rtt, double* round_trips_per_s) {
  // ddsperf reads CYCLONEDDS_URI; without one it would use Cyclone's multicast default.
  if (std::getenv("CYCLONEDDS_URI") == nullptr) {
    setenv("CYCLONEDDS_URI", framegraph::transport::EmbeddedLoopbackConfig().c_str(), 1);
  }
  const std::string id = std::to_string(domain);
  const pid_t pong = fork();
  if (pong == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    execlp("ddsperf", "ddsperf", "-i", id.c_str(), "pong", static_cast<char*>(nullptr));
    _exit(127);
  }
  const std::string command = "ddsperf -i " + id + " -D " + std::to_string(seconds) + " ping 2>&1";
  FILE* ping = popen(command.c_str(), "r");
  std::vector<double> p50, p90, p99, counts;
  if (ping != nullptr) {
    const std::regex line(R"(50% ([\d.]+)us 90% ([\d.]+)us 99% ([\d.]+)us max [\d.]+us cnt (\d+))");
    char buf[1024];
    while (std::fgets(buf, sizeof buf, ping) != nullptr) {
      std::cmatch m;
      if (!std::regex_search(buf, m, line)) continue;
      p50.push_back(2 * std::stod(m[1].str()));
      p90.push_back(2 * std::stod(m[2].str()));
      p99.push_back(2 * std::stod(m[3].str()));
      counts.push_back(std::stod(m[4].str()));
    }
    pclose(ping);
  }
  kill(pong, SIGTERM);
  waitpid(pong, nullptr, 0);
  if (p50.size() < 2) return false;
  for (auto* v : {&p50, &p90, &p99, &counts}) v->erase(v->begin());
  *rtt = {Median(p50), Median(p90), Median(p99)};
  *round_trips_per_s = Median(counts);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = 60;
  bool spawn = false;
  int requests = 20000;
  int spin_us = 100;
  int fresh = 20;
  int ddsperf_s = 0;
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
    } else if (a == "--ddsperf" && has_value) {
      ddsperf_s = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--domain N] [--spawn] [--requests K] [--spin-us US] [--fresh N] [--ddsperf SECONDS] [--dispatch listener]\n", argv[0]);
      return 2;
    }
  }

  Percentiles ddsperf_rtt;
  double ddsperf_rt_s = 0;
  if (ddsperf_s > 0) {
    if (!RunDdsperf(domain + 1, ddsperf_s, &ddsperf_rtt, &ddsperf_rt_s)) {
      std::fputs("ddsperf did not run or printed no intervals (is cyclonedds-tools installed?)\n", stderr);
      return 1;
    }
    std::printf("ddsperf round trip          p50=%.1f p90=%.1f p99=%.1f us  (%.0f round trips/s; twice the printed half-round-trip)\n",
                ddsperf_rtt.p50, ddsperf_rtt.p90, ddsperf_rtt.p99, ddsperf_rt_s);
  }

  std::unique_ptr<framegraph::testing::ServerProcess> server;
  if (spawn) {
    std::vector<std::string> extra;
    if (!dispatch.empty()) extra = {"--dispatch", dispatch};
    server = std::make_unique<framegraph::testing::ServerProcess>(domain, extra);
  }

  framegraph::client::ClientOptions options;
  options.domain_id = domain;
  options.spin = std::chrono::microseconds(spin_us);
  framegraph::client::Client client(options);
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
  if (ddsperf_s > 0) {
    const Percentiles lookup = Of(us);
    std::printf("lookup / ddsperf round trip p50 %.2fx  p99 %.2fx   (/ ddsperf's printed half: p50 %.2fx  p99 %.2fx)\n",
                lookup.p50 / ddsperf_rtt.p50, lookup.p99 / ddsperf_rtt.p99, 2 * lookup.p50 / ddsperf_rtt.p50,
                2 * lookup.p99 / ddsperf_rtt.p99);
  }

  // The same round trip with a ping (no graph work, a one-field reply): what the client library,
  // the wire types and the server's dispatch cost on top of ddsperf, without the lookup.
  us.clear();
  const auto start_p = Clock::now();
  for (int i = 0; i < requests; ++i) {
    const auto t0 = Clock::now();
    auto r = client.Call({framegraph::core::ServiceOp(framegraph::core::PingOp{})}, std::chrono::seconds(1));
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    errors += (r.size() == 1 && std::holds_alternative<framegraph::core::PongResult>(r[0])) ? 0 : 1;
  }
  Report("ping (sync)", us, std::chrono::duration<double>(Clock::now() - start_p).count());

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
      framegraph::client::Client c(options);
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
