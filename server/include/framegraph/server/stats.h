#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "framegraph/core/service.h"

namespace framegraph::server {

/// Reply-latency histogram: 1 µs buckets up to 4 ms, then one overflow bucket. Record() is
/// lock-free and wait-free (one relaxed fetch_add) so the request path never contends on it;
/// TakePercentiles() reads and clears it (a concurrent Record may land in either window).
class LatencyHistogram {
 public:
  static constexpr std::size_t kBuckets = 4096;

  void Record(std::chrono::nanoseconds latency) {
    auto us = static_cast<std::size_t>(latency.count() < 0 ? 0 : latency.count() / 1000);
    if (us >= kBuckets) us = kBuckets - 1;
    buckets_[us].fetch_add(1, std::memory_order_relaxed);
  }

  struct Percentiles {
    double p50_us = 0;
    double p99_us = 0;
    std::uint64_t count = 0;
  };
  /// p50 and p99 (bucket midpoints) of what was recorded since the last call, then clears.
  Percentiles TakePercentiles() {
    std::array<std::uint64_t, kBuckets> snap{};
    std::uint64_t total = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      snap[i] = buckets_[i].exchange(0, std::memory_order_relaxed);
      total += snap[i];
    }
    Percentiles p;
    p.count = total;
    if (total == 0) return p;
    const auto at = [&](double q) {
      const auto rank = static_cast<std::uint64_t>(q * static_cast<double>(total - 1));
      std::uint64_t seen = 0;
      for (std::size_t i = 0; i < kBuckets; ++i) {
        seen += snap[i];
        if (seen > rank) return static_cast<double>(i) + 0.5;
      }
      return static_cast<double>(kBuckets);
    };
    p.p50_us = at(0.50);
    p.p99_us = at(0.99);
    return p;
  }

 private:
  std::array<std::atomic<std::uint64_t>, kBuckets> buckets_{};
};

/// Counters of the request path. Relaxed atomics: each is independent.
struct RequestCounters {
  std::atomic<std::uint64_t> requests{0};  ///< request samples of verified clients
  std::atomic<std::uint64_t> ops{0};
  std::atomic<std::uint64_t> busy{0};      ///< requests refused because a queue was full
  std::atomic<std::uint64_t> queued{0};    ///< requests answered by the workers, not inline
};

/// The numbers a snapshot takes from the rest of the server at the moment it is made.
struct LiveNumbers {
  std::string server_id;
  std::uint64_t frames = 0;
  std::uint64_t transforms_total = 0;
  std::uint64_t dropped_samples = 0;
  std::uint64_t pose_streams = 0;
  std::uint64_t pose_failures = 0;
  std::uint64_t parked_requests = 0;
  std::uint64_t clients = 0;
  std::uint64_t refused_requests = 0;
  std::uint64_t dropped_replies = 0;
  std::uint64_t pending_waits = 0;
  std::uint64_t reply_writers = 0;
  std::uint64_t errors = 0;  ///< error results sent (RequestMetrics::errors)
};

/// framegraph/stats: counters, the latency histogram, and the rates of the last period.
/// Thread-safety: Roll and Snapshot may be called from any thread.
class StatsCollector {
 public:
  using Clock = std::chrono::steady_clock;
  RequestCounters requests;
  LatencyHistogram latency;

  /// Ends a period at `now`: rates and percentiles since the previous Roll.
  void Roll(Clock::time_point now, std::uint64_t transforms_total);
  core::StatsSnapshot Snapshot(const LiveNumbers& live) const;

 private:
  mutable std::mutex mutex_;
  Clock::time_point last_roll_ = Clock::now();
  std::uint64_t last_transforms_ = 0;
  std::uint64_t last_requests_ = 0;
  double transforms_per_s_ = 0;
  double requests_per_s_ = 0;
  double p50_us_ = 0;
  double p99_us_ = 0;
};

}  // namespace framegraph::server
