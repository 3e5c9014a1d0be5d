#include "framegraph/server/health.h"

#include <cstdio>

namespace framegraph::server {

HealthReport JudgeHealth(const std::vector<ThreadBeat>& beats, Heartbeat::Clock::time_point now,
                         Heartbeat::Clock::duration max_silence) {
  HealthReport report;
  report.healthy = true;
  std::string details;
  for (const ThreadBeat& b : beats) {
    const double ago_s = std::chrono::duration<double>(now - b.last).count();
    const bool stuck = now - b.last > max_silence;
    report.healthy = report.healthy && !stuck;
    char line[160];
    std::snprintf(line, sizeof line, "%s: last ran %.3f s ago%s\n", b.name.c_str(), ago_s,
                  stuck ? " (stuck: longer than the limit)" : "");
    details += line;
  }
  char head[96];
  std::snprintf(head, sizeof head, "%s (threads must run at least every %.1f s)\n",
                report.healthy ? "ok" : "unhealthy", std::chrono::duration<double>(max_silence).count());
  report.text = head + details;
  return report;
}

}  // namespace framegraph::server
