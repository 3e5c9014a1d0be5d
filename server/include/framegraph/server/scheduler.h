#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <queue>
#include <thread>
#include <vector>

#include <spdlog/logger.h>

namespace framegraph::server {

/// Runs callbacks at given times: what pose streams, wait timeouts, stats and expiry need. An
/// interface so that the code using it is testable without threads (tests drive a fake).
class Timers {
 public:
  using Clock = std::chrono::steady_clock;
  virtual ~Timers() = default;
  /// Runs `fn` at (or soon after) `at`. Callbacks must be short: they delay each other.
  virtual void At(Clock::time_point at, std::function<void()> fn) = 0;
};

/// Timers on one thread of its own. Thread-safety: At() may be called from any thread, including
/// from a callback. Stop() (or the destructor) drops what has not run. Non-copyable.
class Scheduler final : public Timers {
 public:
  explicit Scheduler(std::shared_ptr<spdlog::logger> log);
  ~Scheduler() override;
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  void At(Clock::time_point at, std::function<void()> fn) override;
  /// Stops the thread after the running callback; later At() calls are ignored. Idempotent.
  void Stop();
  /// Callbacks waiting to run.
  std::size_t size() const;

 private:
  struct Item {
    Clock::time_point at;
    std::uint64_t id;  // FIFO among equal times
    std::function<void()> fn;
    bool operator>(const Item& o) const { return at != o.at ? at > o.at : id > o.id; }
  };
  void Run();

  std::shared_ptr<spdlog::logger> log_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue_;
  std::uint64_t next_id_ = 0;
  bool stopping_ = false;
  std::thread thread_;  // last: starts after the members it uses exist
};

}  // namespace framegraph::server
