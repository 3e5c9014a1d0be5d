#pragma once

// The client's one internal thread: a job queue and a timer queue (client-internal, not installed).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

namespace framegraph::client::internal {

/// Runs jobs and timers, one at a time, on one thread of its own.
///
/// A Client has exactly one: it completes calls that failed before they were sent (a completion
/// never runs inside the call that started it), fails async calls at their deadlines (each
/// deadline is a timer), retries throttled sends, and drives the probe that waits for a server.
/// It is *not* on the reply path: replies are delivered on Cyclone's receive thread, because a
/// thread hand-off costs about a whole DDS round trip on the target machine.
///
/// The thread sleeps until the earliest timer or a job; Schedule() wakes it only for a timer due
/// before the one it sleeps towards, and Cancel() never wakes it. With one timeout for every call
/// that is one wake-up per idle spell rather than one per call (the reaper this replaces first
/// polled every 5 ms: 200 wake-ups a second per client).
///
/// Thread-safety: every method may be called from any thread, the executor's own included, except
/// Stop() (and so the destructor), which must not run on the executor thread. A job may Post,
/// Schedule and Cancel. Jobs run without the executor's lock held.
/// Non-copyable, non-movable (the thread holds `this`).
class Executor {
 public:
  using Clock = std::chrono::steady_clock;
  using Job = std::function<void()>;
  /// Names one scheduled timer (for Cancel). Default-constructed: names none.
  struct TimerId {
    Clock::time_point when{};
    std::uint64_t serial = 0;
  };

  Executor();
  /// Stop().
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  /// Runs `job` on the executor thread, after every job posted before it. Returns false, and
  /// drops the job, once the thread has ended (after Stop()).
  bool Post(Job job);
  /// Runs `job` on the executor thread at `when` (or as soon after as the thread is free); timers
  /// due at the same time run in the order they were scheduled. After Stop() the job is dropped
  /// and the returned id names nothing.
  TimerId Schedule(Clock::time_point when, Job job);
  /// Removes the timer if it has not started running. Returns whether it removed it.
  bool Cancel(const TimerId& id);

  /// Ends the thread: runs every posted job (and the jobs they post), drops the timers that have
  /// not run, joins. Idempotent. Precondition: not called on the executor thread.
  void Stop();

  /// Whether the caller runs on the executor thread.
  bool OnExecutorThread() const { return std::this_thread::get_id() == thread_id_; }
  /// Timers scheduled and not yet run or cancelled.
  std::size_t pending_timers() const;

 private:
  void Loop();

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  std::map<std::pair<Clock::time_point, std::uint64_t>, Job> timers_;
  std::uint64_t next_serial_ = 1;
  // What the thread sleeps towards: min() while it runs (it looks at the queues again before it
  // sleeps, so nobody need wake it), max() while it sleeps with no timer, else the earliest timer.
  Clock::time_point sleeps_until_ = Clock::time_point::min();
  bool stopping_ = false;
  bool ended_ = false;
  std::thread::id thread_id_;
  std::thread thread_;
};

}  // namespace framegraph::client::internal
