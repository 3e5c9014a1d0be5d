#pragma once

#include <atomic>
#include <chrono>
#include <string>
#include <vector>

namespace framegraph::server {

/// When a thread last showed it runs: the thread calls Beat() as it goes round its loop, a health
/// check reads last(). Lock-free. Thread-safety: any thread.
class Heartbeat {
 public:
  using Clock = std::chrono::steady_clock;
  void Beat(Clock::time_point now = Clock::now()) {
    at_.store(now.time_since_epoch().count(), std::memory_order_relaxed);
  }
  Clock::time_point last() const { return Clock::time_point(Clock::duration(at_.load(std::memory_order_relaxed))); }

 private:
  std::atomic<Clock::rep> at_{Clock::now().time_since_epoch().count()};
};

/// One thread's last sign of life, by name ("scheduler", "reply channel").
struct ThreadBeat {
  std::string name;
  Heartbeat::Clock::time_point last;
};

/// /healthz's answer: healthy while every thread has beaten within `max_silence` of `now`; the
/// text names each thread and how long ago it last ran, and says which ones are stuck.
struct HealthReport {
  bool healthy = false;
  std::string text;
};
HealthReport JudgeHealth(const std::vector<ThreadBeat>& beats, Heartbeat::Clock::time_point now,
                         Heartbeat::Clock::duration max_silence);

}  // namespace framegraph::server
