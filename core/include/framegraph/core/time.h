#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace framegraph::core {

/// Times are nanoseconds since the Unix epoch, as ROS 2's tf2::TimePoint. Zero is special at the
/// edges (JSON, CLI, wire): "latest available". Inside the core the latest lookup has its own
/// entry point, so kTimeZero is only ever a sentinel where an API says so.
using Duration = std::chrono::nanoseconds;
using TimePoint = std::chrono::time_point<std::chrono::system_clock, Duration>;
inline constexpr TimePoint kTimeZero{};

/// Seconds (as a double) to the nearest nanosecond. Precondition: finite, and within ±292 years.
TimePoint FromSeconds(double seconds);
double ToSeconds(TimePoint t);
double ToSeconds(Duration d);
inline TimePoint FromNanoseconds(std::int64_t ns) { return TimePoint(Duration(ns)); }
inline std::int64_t ToNanoseconds(TimePoint t) { return t.time_since_epoch().count(); }

/// tf2's displayTimePoint: "%.6f" seconds. Used in error texts so they match tf2's.
std::string FormatSeconds(TimePoint t);

}  // namespace framegraph::core
