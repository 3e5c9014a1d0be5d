#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "framegraph/core/service.h"

namespace framegraph::server {

/// The kinds of op the metrics tell apart: one per contract op name (core::OpName: "set",
/// "lookup", ..., "transform_point" and "transform_pose" apart), plus "unknown" for an op that
/// could not be decoded and for a request that held no ops or too many.
using OpKind = std::uint8_t;
inline constexpr std::size_t kOpKinds = 21;
inline constexpr OpKind kUnknownOp = kOpKinds - 1;

/// The op's kind. Exhaustive by construction (one overload per alternative), like OpName.
OpKind OpKindOf(const core::ServiceOp& op);
/// core::OpName of the kind's ops; "unknown" for kUnknownOp. Precondition: kind < kOpKinds.
std::string_view OpKindName(OpKind kind);

/// Result codes the metrics tell apart: "ok", then every core::ErrorCode by its contract spelling
/// ("LOOKUP", "CONNECTIVITY", ...).
inline constexpr std::size_t kResultCodes = 7;
/// 0 for a success, 1 + the error code for an error.
std::size_t ResultCodeOf(const core::ServiceResult& result);
std::string_view ResultCodeName(std::size_t code);

/// The request path's Prometheus counters: results by op kind and code, and a histogram of
/// request handling time. Everything the request path calls is one or two relaxed fetch_adds on a
/// fixed array (no lock, no allocation, no map); readers (the /metrics handler) load the same
/// atomics. A reader may see a count that a concurrent writer is about to raise, never a torn one.
///
/// Thread-safety: any thread. Non-copyable.
class RequestMetrics {
 public:
  /// Upper bounds of the duration histogram's buckets, in nanoseconds (+Inf is implied): from
  /// 5 µs, below the server's own handling time on the target VM, to 10 s (a big batch behind a
  /// full queue).
  static constexpr std::array<std::int64_t, 19> kBucketBoundsNs = {
      5'000,       10'000,      20'000,      50'000,       100'000,      200'000,      500'000,
      1'000'000,   2'000'000,   5'000'000,   10'000'000,   20'000'000,   50'000'000,   100'000'000,
      250'000'000, 500'000'000, 1'000'000'000, 2'500'000'000, 10'000'000'000};

  RequestMetrics() = default;
  RequestMetrics(const RequestMetrics&) = delete;
  RequestMetrics& operator=(const RequestMetrics&) = delete;

  void CountResult(OpKind kind, std::size_t code) {
    results_[Index(kind, code)].fetch_add(1, std::memory_order_relaxed);
  }
  void CountResult(OpKind kind, const core::ServiceResult& result) { CountResult(kind, ResultCodeOf(result)); }

  /// One request's time from receipt to its reply handed to DDS.
  void RecordDuration(std::chrono::nanoseconds duration) {
    const std::int64_t ns = duration.count() < 0 ? 0 : duration.count();
    std::size_t bucket = 0;
    while (bucket < kBucketBoundsNs.size() && ns > kBucketBoundsNs[bucket]) ++bucket;
    buckets_[bucket].fetch_add(1, std::memory_order_relaxed);
    sum_ns_.fetch_add(static_cast<std::uint64_t>(ns), std::memory_order_relaxed);
  }

  std::uint64_t results(OpKind kind, std::size_t code) const {
    return results_[Index(kind, code)].load(std::memory_order_relaxed);
  }
  /// Results that were errors, over every op kind.
  std::uint64_t errors() const;
  /// Bucket i counts durations in (bound[i-1], bound[i]]; the last one those above every bound.
  std::uint64_t bucket(std::size_t i) const { return buckets_[i].load(std::memory_order_relaxed); }
  std::uint64_t duration_sum_ns() const { return sum_ns_.load(std::memory_order_relaxed); }

 private:
  static std::size_t Index(OpKind kind, std::size_t code) {
    // Out-of-range arguments are a bug; they land in the last cell instead of past the array.
    const std::size_t k = kind < kOpKinds ? kind : kOpKinds - 1;
    const std::size_t c = code < kResultCodes ? code : kResultCodes - 1;
    return k * kResultCodes + c;
  }
  std::array<std::atomic<std::uint64_t>, kOpKinds * kResultCodes> results_{};
  std::array<std::atomic<std::uint64_t>, kBucketBoundsNs.size() + 1> buckets_{};
  std::atomic<std::uint64_t> sum_ns_{0};
};

/// Everything else /metrics reports, read from the server's parts when it is scraped.
struct MetricsGauges {
  std::string server_id;
  std::uint32_t domain = 0;
  std::uint64_t frames = 0;
  std::uint64_t clients = 0;
  std::uint64_t pose_streams = 0;
  std::uint64_t parked_replies = 0;
  std::uint64_t unverified_requests = 0;
  std::uint64_t pending_waits = 0;
  std::uint64_t queued_ops = 0;
  // Counters kept by the parts themselves.
  std::uint64_t transforms_ingested = 0;
  std::uint64_t dropped_invalid = 0;
  std::uint64_t dropped_future = 0;
  std::uint64_t dropped_oversize = 0;
  std::uint64_t requests_received = 0;
  std::uint64_t requests_refused_by_channel = 0;  ///< unverified or undecodable, over the channel's caps
  std::uint64_t requests_busy = 0;                ///< refused because the work queue was full
  std::uint64_t replies_dropped = 0;
  std::uint64_t reply_writers = 0;  ///< reply-partition buckets with a writer (at most 256)
  std::uint64_t pose_samples = 0;
  std::uint64_t pose_failures = 0;
  // The shared-memory segment (docs/shared-memory.md); all 0 without one.
  std::uint64_t shm_bytes = 0;
  std::uint64_t shm_frames_refused = 0;
  std::uint64_t shm_history_truncations = 0;
};

/// The server's version, as /metrics and the status page report it (the CMake project version).
std::string_view ServerVersion();

/// /metrics: the Prometheus text exposition format 0.0.4, every family with HELP and TYPE lines.
/// Every (op, code) pair is written, zeros included, so a rate() sees a series from its start.
std::string PrometheusText(const RequestMetrics& requests, const MetricsGauges& gauges);

/// The Content-Type of PrometheusText.
inline constexpr std::string_view kPrometheusContentType = "text/plain; version=0.0.4; charset=utf-8";

}  // namespace framegraph::server
