#pragma once

// The two clocks of a load run: steady time for latencies and phase bounds, wall time for the
// publisher's stamps (what the server stores and the checks expect).
#include <chrono>
#include <cstdint>

namespace framegraph::load {

using Clock = std::chrono::steady_clock;

/// Steady clock, ns.
inline std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}
/// Wall clock, ns since the epoch.
inline std::int64_t SystemNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
/// A steady-clock ns value as a time point (for sleep_until).
inline Clock::time_point SteadyAt(std::int64_t steady_ns) { return Clock::time_point(std::chrono::nanoseconds(steady_ns)); }

}  // namespace framegraph::load
