#pragma once

// What a load run reports: the JSON object of --json (written with nlohmann::json; the keys that
// tests/load/report.py and compare.sh read) and the table printed otherwise, plus the --check rule.
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "checker.h"
#include "options.h"

namespace framegraph::load {

/// Latency percentiles in µs: nearest rank on the sorted union of every sample (no averages of
/// averages).
struct Percentiles {
  double p50 = 0, p90 = 0, p99 = 0, p999 = 0, max = 0, mean = 0;
};
Percentiles ComputePercentiles(std::vector<std::uint32_t> latency_ns);

/// One group of clients over one phase.
struct GroupReport {
  Counts counts;
  double window_s = 0;  // first send to last reply
  Percentiles latency;
  double rps() const { return window_s > 0 ? static_cast<double>(counts.requests) / window_s : 0; }
  double ops_per_s() const { return window_s > 0 ? static_cast<double>(counts.ops) / window_s : 0; }
};
GroupReport Summarise(const ClientResult& r);

/// A fairness run (--flooder): the normal clients alone, then beside the flooder.
struct FairnessReport {
  FlooderOptions flooder;
  double phase_s = 0;
  GroupReport unloaded;  // normal clients, phase 1
  GroupReport loaded;    // the same clients, phase 2
  GroupReport flooder_client;
};

struct PublisherReport {
  std::uint64_t transforms_sent = 0, samples = 0, late_ticks = 0, send_errors = 0;
  double active_s = 0;
  double transforms_per_s() const { return active_s > 0 ? static_cast<double>(transforms_sent) / active_s : 0; }
};

struct ServerReport {
  bool healthy = false;
  double cpu_s = -1, cpu_s_during_run = -1;
  long peak_rss_kb = -1;
  TransformAccount transforms;
  std::uint64_t errors = 0;
};

struct RunReport {
  Options options;
  GroupReport all;  // every request of the run (every client, every phase)
  PublisherReport publisher;
  ServerReport server;
  double self_cpu_s = 0, children_cpu_s = 0, process_total_cpu_s = 0;
  double busy_cores = -1;
  std::vector<std::string> failures;  // samples, at most kMaxReportedFailures
  std::optional<FairnessReport> fairness;
  static constexpr std::size_t kMaxReportedFailures = 10;

  /// Every process's CPU on the machine (server, clients, publisher, anything else) per request;
  /// -1 when unknown.
  double cpu_us_per_request() const {
    return busy_cores > 0 && all.rps() > 0 ? busy_cores / all.rps() * 1e6 : -1;
  }
};

/// The --json object. Keys keep framegraph-load's historical order (ordered_json).
nlohmann::ordered_json ToJson(const RunReport& r);
/// The human-readable table.
void PrintTable(const RunReport& r, std::FILE* out);
/// The --check rule: every reply right (or behind the publisher, up to half), nothing lost, the server
/// healthy and its counters sane.
/// At most this fraction of requests may be "behind publisher" (Counts::behind) in a passing run.
/// Each one is a checked answer (the latest data it names is a published stamp before the asked
/// time), and lost transforms are caught by the server's account, not by this rule; the cap only
/// keeps a run from passing that checked few values. Half, not a few percent: two suites side by
/// side on 2 cores starve the publisher past the clients' 0.5 s margin for seconds at a time
/// (load.pipelined_callback_clients: 86 of 967 requests behind, nothing wrong, on 2026-12-18).
inline constexpr double kMaxBehindFraction = 0.5;
bool Passed(const RunReport& r);

}  // namespace framegraph::load
