#include "framegraph/core/time.h"

#include <cmath>
#include <cstdio>

namespace framegraph::core {

TimePoint FromSeconds(double seconds) {
  return TimePoint(Duration(static_cast<std::int64_t>(std::llround(seconds * 1e9))));
}

double ToSeconds(Duration d) { return static_cast<double>(d.count()) * 1e-9; }

double ToSeconds(TimePoint t) { return ToSeconds(t.time_since_epoch()); }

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
