#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "framegraph/core/result.h"

namespace framegraph::core {

/// Sample stamps and lookup times: nanoseconds since the Unix epoch, as ROS 2's tf2::TimePoint.
/// Inside the core a TimePoint is always a point in time, including kTimeZero (1970-01-01): no
/// TimePoint value means "latest". A query for the latest data says so with its own entry point
/// (FrameGraph::LookupLatest, CanTransformLatest) or with QueryTime::Latest().
///
/// At the edges (the JSON-lines contract, the CLI, the DDS wire) 0 keeps tf2's meaning "latest"
/// (tf2's TimePointZero); QueryTime::FromEdge is the one place that reads it so. A lookup reply's
/// stamp of 0 means "valid at all times" (a chain of static edges only), as in tf2.
using Duration = std::chrono::nanoseconds;
using TimePoint = std::chrono::time_point<std::chrono::system_clock, Duration>;
inline constexpr TimePoint kTimeZero{};

/// Arrival times (when a sample reached the graph): a monotonic clock, unaffected by the stamps
/// publishers choose (simulated time, clocks set wrong). Frame expiry measures silence with it.
using SteadyTime = std::chrono::steady_clock::time_point;

/// When a query looks: at a TimePoint, or at the latest time the whole chain has data for.
/// Value type; copyable. Not implicitly made from a TimePoint: a caller says which one it means.
class QueryTime {
 public:
  /// The latest common time of the chain (tf2's getLatestCommonTime).
  static constexpr QueryTime Latest() { return QueryTime(); }
  /// Exactly `t` (interpolated between samples).
  static constexpr QueryTime At(TimePoint t) { return QueryTime(t); }
  /// The edge convention: kTimeZero asks for the latest, any other value for exactly that time.
  static constexpr QueryTime FromEdge(TimePoint t) { return t == kTimeZero ? Latest() : At(t); }

  constexpr bool is_latest() const { return !time_.has_value(); }
  /// Precondition: !is_latest().
  constexpr TimePoint time() const { return *time_; }
  /// The edge spelling: kTimeZero for Latest().
  constexpr TimePoint ToEdge() const { return time_.value_or(kTimeZero); }

  friend constexpr bool operator==(const QueryTime&, const QueryTime&) = default;

 private:
  constexpr QueryTime() = default;
  explicit constexpr QueryTime(TimePoint t) : time_(t) {}
  std::optional<TimePoint> time_;
};

/// Seconds (as a double) to the nearest nanosecond. Precondition: finite, and |seconds| <=
/// kMaxSeconds (use TimeFromSeconds where the value comes from outside).
TimePoint FromSeconds(double seconds);
double ToSeconds(TimePoint t);
double ToSeconds(Duration d);
inline TimePoint FromNanoseconds(std::int64_t ns) { return TimePoint(Duration(ns)); }
inline std::int64_t ToNanoseconds(TimePoint t) { return t.time_since_epoch().count(); }

/// The largest |seconds| FromSeconds accepts: int64 nanoseconds reach ±9.22e9 s (±292 years).
inline constexpr double kMaxSeconds = 9.2e9;

/// FromSeconds for a value from outside (JSON, a command line): refuses NaN and infinities
/// (`field "time" must be finite, got nan`) and |seconds| > kMaxSeconds (`field "time" is out of
/// range: 1e+300 s (...)`), both kInvalidArgument naming `field`.
Result<TimePoint> TimeFromSeconds(double seconds, std::string_view field);

/// The times the DDS wire carries: {int32 sec, uint32 nanosec}, ROS 2's builtin_interfaces/Time,
/// so whole seconds in [-2^31, 2^31), i.e. up to 2038-01-19T03:14:08Z (exclusive).
inline constexpr std::int64_t kWireSecondsMin = -(std::int64_t{1} << 31);
inline constexpr std::int64_t kWireSecondsEnd = std::int64_t{1} << 31;  ///< exclusive

/// Ok if `t` fits the wire (kWireSecondsMin s <= t < kWireSecondsEnd s); otherwise kInvalidArgument:
///   field "stamp" is outside the range the DDS wire carries: 4294967297.250000 s is not in
///   [-2147483648, 2147483648) s (int32 seconds, as ROS 2 stamps)
/// core::Execute applies it to every time of every request, and the wire mapping applies it before
/// writing one, so `batch --local` and the service refuse such a time with the same text instead
/// of wrapping it.
Status ValidateWireTime(TimePoint t, std::string_view field);

/// tf2's displayTimePoint: "%.6f" seconds, exact for every TimePoint (no double rounding). Used in
/// tf2's error texts so they read as tf2's; every other number uses FormatNumber (format.h).
std::string FormatSeconds(TimePoint t);

}  // namespace framegraph::core
