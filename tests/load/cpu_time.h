#pragma once

// CPU time of this process or its reaped children, for the load tools' cost reports.
#include <sys/resource.h>

namespace framegraph::load {

/// User + system CPU seconds of `who` (RUSAGE_SELF or RUSAGE_CHILDREN).
inline double CpuSeconds(int who) {
  rusage ru{};
  getrusage(who, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
}

}  // namespace framegraph::load
