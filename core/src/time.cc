#include "framegraph/core/time.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include "framegraph/core/checks.h"
#include "framegraph/core/format.h"
#include "framegraph/core/str_cat.h"

namespace framegraph::core {

TimePoint FromSeconds(double seconds) {
  return TimePoint(Duration(static_cast<std::int64_t>(std::llround(seconds * 1e9))));
}

double ToSeconds(Duration d) { return static_cast<double>(d.count()) * 1e-9; }

double ToSeconds(TimePoint t) { return ToSeconds(t.time_since_epoch()); }

Result<TimePoint> TimeFromSeconds(double seconds, std::string_view field) {
  if (Status s = CheckFinite(seconds, field); !s) return std::move(s).error();
  if (std::abs(seconds) > kMaxSeconds) {
    return InvalidArgument(StrCat("field \"", field, "\" is out of range: ", FormatNumber(seconds),
                                  " s (times are seconds since 1970, at most 9.2e9 in magnitude)"));
  }
  return FromSeconds(seconds);
}

Status ValidateWireTime(TimePoint t, std::string_view field) {
  constexpr std::int64_t kNsPerSecond = 1'000'000'000;
  // Floor division: -0.5 s is {sec -1, nanosec 5e8} on the wire, inside the range.
  const std::int64_t ns = ToNanoseconds(t);
  std::int64_t sec = ns / kNsPerSecond;
  if (ns % kNsPerSecond < 0) --sec;
  if (sec >= kWireSecondsMin && sec < kWireSecondsEnd) return Ok{};
  return InvalidArgument(StrCat("field \"", field, "\" is outside the range the DDS wire carries: ", FormatSeconds(t),
                                " s is not in [", std::to_string(kWireSecondsMin), ", ", std::to_string(kWireSecondsEnd),
                                ") s (int32 seconds, as ROS 2 stamps)"));
}

std::string FormatSeconds(TimePoint t) {
  // Split into whole seconds and nanoseconds so large stamps keep all six decimals exactly.
  const std::int64_t ns = ToNanoseconds(t);
  const std::int64_t whole = ns / 1'000'000'000;
  std::int64_t frac_ns = ns % 1'000'000'000;
  const bool negative = ns < 0;
  if (negative) frac_ns = -frac_ns;
  // Round to microseconds like printf("%.6f") would.
  std::int64_t micros = (frac_ns + 500) / 1000;
  std::int64_t secs = whole < 0 ? -whole : whole;
  if (micros == 1'000'000) {
    micros = 0;
    ++secs;
  }
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%s%lld.%06lld", negative ? "-" : "", static_cast<long long>(secs),
                static_cast<long long>(micros));
  return buffer;
}

}  // namespace framegraph::core
