#include "report.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <string>
#include <vector>

namespace framegraph::load {
namespace {

using Json = nlohmann::ordered_json;

/// Rounded to `digits` decimals for the JSON (the precision the old printf output had).
double Round(double v, int digits) {
  if (!std::isfinite(v)) return v;
  const double scale = std::pow(10.0, digits);
  return std::round(v * scale) / scale;
}

Json LatencyJson(const Percentiles& p) {
  return Json{{"p50", Round(p.p50, 2)},   {"p90", Round(p.p90, 2)}, {"p99", Round(p.p99, 2)},
              {"p999", Round(p.p999, 2)}, {"max", Round(p.max, 2)}, {"mean", Round(p.mean, 2)}};
}

Json GroupJson(const GroupReport& g) {
  return Json{{"requests", g.counts.requests},
              {"ops", g.counts.ops},
              {"ok", g.counts.ok},
              {"duration_s", Round(g.window_s, 3)},
              {"throughput_rps", Round(g.rps(), 1)},
              {"ops_per_s", Round(g.ops_per_s(), 1)},
              {"latency_us", LatencyJson(g.latency)}};
}

}  // namespace

Percentiles ComputePercentiles(std::vector<std::uint32_t> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return static_cast<double>(v[std::min(rank == 0 ? 0 : rank - 1, v.size() - 1)]) / 1000.0;
  };
  p.p50 = at(0.50);
  p.p90 = at(0.90);
  p.p99 = at(0.99);
  p.p999 = at(0.999);
  p.max = static_cast<double>(v.back()) / 1000.0;
  double sum = 0;
  for (auto x : v) sum += static_cast<double>(x);
  p.mean = sum / static_cast<double>(v.size()) / 1000.0;
  return p;
}

GroupReport Summarise(const ClientResult& r) {
  GroupReport g;
  g.counts = r.counts;
  g.window_s = r.counts.last_reply_ns > r.counts.first_send_ns
                   ? static_cast<double>(r.counts.last_reply_ns - r.counts.first_send_ns) * 1e-9
                   : 0;
  g.latency = ComputePercentiles(r.latency_ns);
  return g;
}

Json ToJson(const RunReport& r) {
  const Options& o = r.options;
  const Counts& c = r.all.counts;
  Json j;
  j["clients"] = o.clients;
  j["client_mode"] = ToString(o.client_mode);
  j["api"] = ToString(o.api);
  j["pipeline"] = o.pipeline;
  j["server_cpus"] = o.server_cpus;
  j["client_cpus"] = o.client_cpus;
  j["mix"] = ToString(o.mix);
  j["batch_size"] = o.batch_size;
  j["frames"] = o.frames;
  j["publish_hz"] = o.publish_hz;
  j["rate_hz"] = o.rate_hz;
  j["requests"] = c.requests;
  j["ops"] = c.ops;
  j["ok"] = c.ok;
  j["wrong"] = c.wrong;
  j["errors"] = c.errors;
  j["timeouts"] = c.timeouts;
  j["foreign_replies"] = c.foreign;
  j["late_replies"] = c.late;
  j["throttled_sends"] = c.throttled;
  j["connect_failures"] = c.connect_failures;
  j["duration_s"] = Round(r.all.window_s, 3);
  j["throughput_rps"] = Round(r.all.rps(), 1);
  j["ops_per_s"] = Round(r.all.ops_per_s(), 1);
  j["latency_us"] = LatencyJson(r.all.latency);
  j["publisher"] = Json{{"transforms_sent", r.publisher.transforms_sent},
                        {"samples", r.publisher.samples},
                        {"late_ticks", r.publisher.late_ticks},
                        {"send_errors", r.publisher.send_errors},
                        {"active_s", Round(r.publisher.active_s, 3)},
                        {"transforms_per_s", Round(r.publisher.transforms_per_s(), 0)}};
  const ServerReport& s = r.server;
  j["server"] = Json{{"healthy", s.healthy},
                     {"cpu_s", Round(s.cpu_s, 3)},
                     {"cpu_s_during_run", Round(s.cpu_s_during_run, 3)},
                     {"peak_rss_kb", s.peak_rss_kb},
                     {"transforms_received", s.transforms.received},
                     {"dropped_samples", s.transforms.dropped},
                     {"lost_samples", s.transforms.lost},
                     {"errors", s.errors},
                     {"counters_consistent", s.transforms.consistent}};
  j["load_cpu_s"] = Json{{"self", Round(r.self_cpu_s, 3)},
                         {"children", Round(r.children_cpu_s, 3)},
                         {"process_total", Round(r.process_total_cpu_s, 3)}};
  j["machine"] = Json{{"busy_cores", Round(r.busy_cores, 3)}, {"cpu_us_per_request", Round(r.cpu_us_per_request(), 2)}};
  j["failures"] = r.failures;
  j["behind_publisher"] = c.behind;  // newer than the keys above: appended, so their order holds
  if (r.fairness) {
    const FairnessReport& f = *r.fairness;
    const double unloaded_p99 = f.unloaded.latency.p99;
    j["fairness"] = Json{
        {"flooder", Json{{"batch_size", f.flooder.batch_size}, {"pipeline", f.flooder.pipeline}, {"nice", f.flooder.nice}}},
        {"phase_s", f.phase_s},
        {"unloaded", GroupJson(f.unloaded)},
        {"loaded", GroupJson(f.loaded)},
        {"flooder_client", GroupJson(f.flooder_client)},
        {"p99_loaded_over_unloaded", unloaded_p99 > 0 ? Round(f.loaded.latency.p99 / unloaded_p99, 3) : -1.0}};
  }
  return j;
}

void PrintTable(const RunReport& r, std::FILE* out) {
  const Options& o = r.options;
  const Counts& c = r.all.counts;
  const Percentiles& p = r.all.latency;
  const TransformAccount& t = r.server.transforms;
  std::fprintf(out, "framegraph-load: %d clients (%s, %s calls, %d in flight each), mix %s, %d frames at %g Hz, domain %d\n",
               o.clients, std::string(ToString(o.client_mode)).c_str(), std::string(ToString(o.api)).c_str(), o.pipeline,
               std::string(ToString(o.mix)).c_str(), o.frames, o.publish_hz, o.domain);
  std::fprintf(out, "  %-22s %12" PRIu64 "   (ops %" PRIu64 ")\n", "requests", c.requests, c.ops);
  std::fprintf(out, "  %-22s %12" PRIu64 "\n", "ok", c.ok);
  std::fprintf(out, "  %-22s %12" PRIu64 "\n", "wrong", c.wrong);
  std::fprintf(out, "  %-22s %12" PRIu64 "\n", "errors", c.errors);
  std::fprintf(out, "  %-22s %12" PRIu64 "\n", "timeouts", c.timeouts);
  if (c.behind > 0) std::fprintf(out, "  %-22s %12" PRIu64 "\n", "behind publisher", c.behind);
  std::fprintf(out, "  %-22s %12" PRIu64 " / %" PRIu64 "\n", "foreign / late replies", c.foreign, c.late);
  std::fprintf(out, "  %-22s %12" PRIu64 "\n", "throttled sends", c.throttled);
  std::fprintf(out, "  %-22s %12.1f req/s  (%.1f ops/s over %.2f s)\n", "throughput", r.all.rps(), r.all.ops_per_s(),
               r.all.window_s);
  std::fprintf(out, "  %-22s p50 %.1f  p90 %.1f  p99 %.1f  p99.9 %.1f  max %.1f  (mean %.1f)\n", "latency us", p.p50,
               p.p90, p.p99, p.p999, p.max, p.mean);
  std::fprintf(out, "  %-22s sent %" PRIu64 ", received %" PRIu64 ", dropped %" PRIu64 ", lost %lld\n", "transforms",
               r.publisher.transforms_sent, t.received, t.dropped, static_cast<long long>(t.lost));
  if (!t.consistent) std::fprintf(out, "  %-22s %s\n", "server counters", t.why.c_str());
  std::fprintf(out, "  %-22s %s, cpu %.2f s (run %.2f s), peak RSS %ld kB\n", "server",
               r.server.healthy ? "healthy" : "UNHEALTHY", r.server.cpu_s, r.server.cpu_s_during_run,
               r.server.peak_rss_kb);
  std::fprintf(out, "  %-22s self %.2f s, children %.2f s\n", "load generator cpu", r.self_cpu_s, r.children_cpu_s);
  std::fprintf(out, "  %-22s %.2f cores busy, %.1f us of CPU per request (all processes)\n", "machine", r.busy_cores,
               r.cpu_us_per_request());
  if (r.fairness) {
    const FairnessReport& f = *r.fairness;
    const auto line = [&](const char* what, const GroupReport& g) {
      std::fprintf(out, "  %-22s %8" PRIu64 " req  p50 %.1f  p99 %.1f  max %.1f us  (%.1f ops/s)\n", what, g.counts.requests,
                   g.latency.p50, g.latency.p99, g.latency.max, g.ops_per_s());
    };
    std::fprintf(out, "  fairness: %.1f s alone, then %.1f s beside one flooder (%d ops per request, %d in flight, nice %d)\n",
                 f.phase_s, f.phase_s, f.flooder.batch_size, f.flooder.pipeline, f.flooder.nice);
    line("normal, unloaded", f.unloaded);
    line("normal, loaded", f.loaded);
    line("flooder", f.flooder_client);
    if (f.unloaded.latency.p99 > 0) {
      std::fprintf(out, "  %-22s %.2fx\n", "p99 loaded/unloaded", f.loaded.latency.p99 / f.unloaded.latency.p99);
    }
  }
  for (const auto& w : r.failures) std::fprintf(out, "  failure: %s\n", w.c_str());
}

bool Passed(const RunReport& r) {
  const Counts& c = r.all.counts;
  const TransformAccount& t = r.server.transforms;
  return c.wrong == 0 && c.errors == 0 && c.timeouts == 0 && c.foreign == 0 && c.late == 0 && c.connect_failures == 0 &&
         c.ok + c.behind == c.requests && static_cast<double>(c.behind) <= kMaxBehindFraction * static_cast<double>(c.requests) &&
         c.requests > 0 && t.consistent && t.lost == 0 && t.dropped == 0 && r.server.healthy;
}

}  // namespace framegraph::load
