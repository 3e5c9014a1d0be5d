#include "stats_command.h"

#include <iostream>

#include <nlohmann/json.hpp>

namespace framegraph::cli {

CLI::App* StatsCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand("stats", "Print the framegraphd service's statistics.");
  app->add_flag("--json", json_, "One JSON object instead of text");
  flags_.Add(app, "Seconds to wait for the service");
  return app;
}

int StatsCommand::Run() {
  std::unique_ptr<client::Client> client = ConnectToServer(flags_, "stats");
  if (client == nullptr) return 1;
  const core::Result<core::StatsSnapshot> stats = client->Stats(flags_.timeout());
  if (!stats) {
    std::cerr << "framegraph stats: " << core::ToString(stats.error().code) << ": " << stats.error().message << '\n';
    return 1;
  }
  const core::StatsSnapshot& s = *stats;
  if (json_) {
    nlohmann::ordered_json j{{"server_id", s.server_id},
                             {"stamp", core::ToSeconds(s.stamp)},
                             {"frames", s.frames},
                             {"transforms_total", s.transforms_total},
                             {"transforms_per_s", s.transforms_per_s},
                             {"requests_total", s.requests_total},
                             {"requests_per_s", s.requests_per_s},
                             {"reply_latency_p50_us", s.reply_latency_p50_us},
                             {"reply_latency_p99_us", s.reply_latency_p99_us},
                             {"errors", s.errors},
                             {"dropped_samples", s.dropped_samples},
                             {"pose_streams", s.pose_streams},
                             {"pose_failures", s.pose_failures},
                             {"parked_requests", s.parked_requests},
                             {"clients", s.clients},
                             {"refused_requests", s.refused_requests},
                             {"dropped_replies", s.dropped_replies},
                             {"pending_waits", s.pending_waits},
                             {"reply_writers", s.reply_writers}};
    std::cout << j.dump() << '\n';
    return 0;
  }
  std::cout << "server               " << s.server_id << "  (domain " << flags_.domain << ")\n"
            << "stamp                " << StampText(s.stamp) << '\n'
            << "frames               " << s.frames << '\n'
            << "transforms           " << s.transforms_total << " total, " << Fixed(s.transforms_per_s, 1) << " /s\n"
            << "requests             " << s.requests_total << " total, " << Fixed(s.requests_per_s, 1) << " /s\n"
            << "reply latency        p50 " << Fixed(s.reply_latency_p50_us, 1) << " us, p99 "
            << Fixed(s.reply_latency_p99_us, 1) << " us\n"
            << "errors               " << s.errors << '\n'
            << "dropped samples      " << s.dropped_samples << '\n'
            << "pose streams         " << s.pose_streams << " (" << s.pose_failures << " failed ticks)\n"
            << "parked requests      " << s.parked_requests << '\n'
            << "clients              " << s.clients << '\n'
            << "refused requests     " << s.refused_requests << '\n'
            << "dropped replies      " << s.dropped_replies << '\n'
            << "pending waits        " << s.pending_waits << '\n'
            << "reply writers        " << s.reply_writers << '\n';
  return 0;
}

CLI::App* HealthCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "health", "Exit 0 only if framegraphd answers a request within --timeout; prints one line. For probes.");
  flags_.Add(app, "Seconds to wait for the answer");
  app->footer("Exit status: 0 healthy, 1 no answer in time (or DDS unavailable), 2 usage error.");
  return app;
}

int HealthCommand::Run() {
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<client::Client> client = MakeClient(flags_, "health");
  if (client == nullptr) return 1;
  const core::Status answered = client->Ping(flags_.timeout());
  const double elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!answered) {
    std::cerr << "unhealthy: no framegraphd answered on DDS domain " << flags_.domain << " within "
              << Fixed(flags_.timeout_s, 3) << " s: " << answered.error().message << "\n";
    return 1;
  }
  std::cout << "healthy: framegraphd answered on DDS domain " << flags_.domain << " in " << Fixed(elapsed_ms, 1)
            << " ms\n";
  return 0;
}

}  // namespace framegraph::cli
