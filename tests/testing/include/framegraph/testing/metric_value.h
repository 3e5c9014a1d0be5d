#pragma once

// Reading framegraphd's /metrics (Prometheus exposition text) in tests.

#include <sstream>
#include <string>

namespace framegraph::testing {

/// The value of the sample line `series` (name and labels exactly as written) in exposition text,
/// or -1 when absent.
inline double MetricValue(const std::string& text, const std::string& series) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

}  // namespace framegraph::testing
