#include "monitor_command.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "framegraph/client/transform_subscription.h"

namespace framegraph::cli {
namespace {

// Per child frame: what arrived, and how late.
struct FrameStats {
  std::string parent;
  std::string authority;
  bool is_static = false;
  std::uint64_t messages = 0;
  std::chrono::steady_clock::time_point first_rx{};
  std::chrono::steady_clock::time_point last_rx{};
  double delay_sum_s = 0;
  double delay_max_s = 0;
};

/// Counts one arrived transform, received at `now` (wall clock, the stamps' clock) and `rx` (steady).
void Record(const core::SetRequest& t, core::TimePoint now, std::chrono::steady_clock::time_point rx,
            std::map<std::string, FrameStats>& stats) {
  FrameStats& s = stats[t.child];
  s.parent = t.parent;
  s.authority = t.authority;
  s.is_static = t.is_static;
  if (s.messages == 0) s.first_rx = rx;
  s.last_rx = rx;
  ++s.messages;
  // A static transform's stamp is when it was set, so its "delay" is its age: not shown.
  if (!t.is_static) {
    const double delay_s = core::ToSeconds(now - t.stamp);
    s.delay_sum_s += delay_s;
    s.delay_max_s = s.messages == 1 ? delay_s : std::max(s.delay_max_s, delay_s);
  }
}

void Print(const std::map<std::string, FrameStats>& stats, double elapsed_s) {
  std::printf("\nframegraph monitor: %.1f s, %zu frames (subscribed to framegraph/tf and framegraph/tf_static)\n",
              elapsed_s, stats.size());
  std::printf("%-24s %-20s %10s %10s %12s %12s  %s\n", "FRAME", "PARENT", "MESSAGES", "RATE [Hz]", "DELAY AVG [s]",
              "DELAY MAX [s]", "AUTHORITY");
  for (const auto& [child, s] : stats) {
    std::string rate = "static";
    std::string avg = "-";
    std::string max = "-";
    if (!s.is_static) {
      const double span_s = std::chrono::duration<double>(s.last_rx - s.first_rx).count();
      rate = s.messages > 1 && span_s > 0 ? Fixed(static_cast<double>(s.messages - 1) / span_s, 2) : "-";
      avg = Fixed(s.delay_sum_s / static_cast<double>(s.messages), 6);
      max = Fixed(s.delay_max_s, 6);
    }
    std::printf("%-24s %-20s %10llu %10s %13s %13s  %s\n", child.c_str(), s.parent.c_str(),
                static_cast<unsigned long long>(s.messages), rate.c_str(), avg.c_str(), max.c_str(),
                s.authority.c_str());
  }
  std::fflush(stdout);
}

}  // namespace

CLI::App* MonitorCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "monitor",
      "Per-frame message rate and delay (receive time minus stamp, average and maximum), like tf2_monitor, "
      "refreshed every --interval.");
  app->add_option("--duration", duration_s_, "Stop after S seconds (0 = until Ctrl-C)")->check(CLI::NonNegativeNumber);
  app->add_option("--interval", interval_s_, "Seconds between reports")->capture_default_str()->check(
      CLI::Range(0.05, 3600.0));
  app->add_flag("--once", once_, "Print only the final report (with --duration)");
  flags_.Add(app, "Unused by monitor (it needs no server)");
  app->footer(
      "monitor subscribes to framegraph/tf and framegraph/tf_static itself: delay is measured on arrival, which\n"
      "only a subscriber sees, every message is counted, and it works without a running framegraphd.\n"
      "Rates are over the whole run; static frames show 'static' and no delay.");
  return app;
}

int MonitorCommand::Run() {
  if (once_ && duration_s_ <= 0) {
    std::cerr << "framegraph monitor: --once needs --duration\n";
    return 2;
  }
  InstallStopHandler();
  std::unique_ptr<client::Client> client = MakeClient(flags_, "monitor");
  if (client == nullptr) return 1;
  try {
    std::mutex mutex;  // stats: the subscription's callbacks run on Cyclone's threads
    std::map<std::string, FrameStats> stats;
    // Delay is measured in the callback, as each sample arrives.
    client::TransformSubscription subscription(*client, [&](const std::vector<core::SetRequest>& transforms) {
      const core::TimePoint now = Now();
      const auto rx = std::chrono::steady_clock::now();
      std::lock_guard lock(mutex);
      for (const core::SetRequest& t : transforms) Record(t, now, rx, stats);
    });
    auto snapshot = [&] {
      std::lock_guard lock(mutex);
      return stats;
    };
    const auto start = std::chrono::steady_clock::now();
    const auto end = duration_s_ > 0 ? start + std::chrono::nanoseconds(static_cast<std::int64_t>(duration_s_ * 1e9))
                                     : std::chrono::steady_clock::time_point::max();
    const auto interval = std::chrono::nanoseconds(static_cast<std::int64_t>(interval_s_ * 1e9));
    auto elapsed_s = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    for (auto next_report = start + interval;; next_report += interval) {
      // Ctrl-C or the end of --duration ends the loop; SleepUntil honours both promptly.
      const bool last = next_report >= end;
      if (!SleepUntil(last ? end : next_report) || last) break;
      if (!once_) Print(snapshot(), elapsed_s());
    }
    Print(snapshot(), elapsed_s());
  } catch (const std::exception& e) {
    std::cerr << "framegraph monitor: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
