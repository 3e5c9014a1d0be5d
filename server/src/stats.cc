#include "framegraph/server/stats.h"

namespace framegraph::server {

void StatsCollector::Roll(Clock::time_point now, std::uint64_t transforms_total) {
  const LatencyHistogram::Percentiles p = latency.TakePercentiles();
  const std::uint64_t requests_total = requests.requests.load(std::memory_order_relaxed);
  std::lock_guard lock(mutex_);
  const double dt = std::chrono::duration<double>(now - last_roll_).count();
  // Counters only grow, but a snapshot from before a restart of the counter source must never
  // turn into a huge unsigned difference: a decrease counts as no traffic.
  const auto delta = [](std::uint64_t now_total, std::uint64_t before) {
    return now_total >= before ? static_cast<double>(now_total - before) : 0.0;
  };
  transforms_per_s_ = dt > 0 ? delta(transforms_total, last_transforms_) / dt : 0;
  requests_per_s_ = dt > 0 ? delta(requests_total, last_requests_) / dt : 0;
  if (p.count > 0) {
    p50_us_ = p.p50_us;
    p99_us_ = p.p99_us;
  }
  last_transforms_ = transforms_total;
  last_requests_ = requests_total;
  last_roll_ = now;
}

core::StatsSnapshot StatsCollector::Snapshot(const LiveNumbers& live) const {
  core::StatsSnapshot s;
  {
    std::lock_guard lock(mutex_);
    s.transforms_per_s = transforms_per_s_;
    s.requests_per_s = requests_per_s_;
    s.reply_latency_p50_us = p50_us_;
    s.reply_latency_p99_us = p99_us_;
  }
  s.server_id = live.server_id;
  s.stamp = std::chrono::time_point_cast<core::Duration>(std::chrono::system_clock::now());
  s.frames = live.frames;
  s.transforms_total = live.transforms_total;
  s.requests_total = requests.requests.load(std::memory_order_relaxed);
  s.errors = live.errors;
  s.dropped_samples = live.dropped_samples;
  s.pose_streams = live.pose_streams;
  s.pose_failures = live.pose_failures;
  s.parked_requests = live.parked_requests;
  s.clients = live.clients;
  s.refused_requests = live.refused_requests + requests.busy.load(std::memory_order_relaxed);
  s.dropped_replies = live.dropped_replies;
  s.pending_waits = live.pending_waits;
  s.reply_writers = live.reply_writers;
  return s;
}

}  // namespace framegraph::server
