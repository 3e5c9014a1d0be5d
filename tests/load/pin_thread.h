#pragma once

// Pins the calling thread to one CPU, for the load-test probes that measure placement
// (framegraph-udp-floor, framegraph-cache-bounce). Throws std::runtime_error naming the CPU.
#include <pthread.h>
#include <sched.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace framegraph::load {

inline void PinThisThread(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set); rc != 0) {
    throw std::runtime_error("pthread_setaffinity_np(" + std::to_string(cpu) + "): " + std::strerror(rc));
  }
}

}  // namespace framegraph::load
