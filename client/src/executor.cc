#include "executor.h"

#include <cstdlib>
#include <vector>

#include "framegraph/transport/entity.h"
#include "guarded.h"

namespace framegraph::client::internal {
namespace {

// The thread entry's barrier (STYLE.md §4): a job that throws is logged, and the next one runs.
void RunGuarded(const Executor::Job& job) { Guarded("client executor: a job failed", job); }

}  // namespace

Executor::Executor() {
  // thread_id_ is written before any caller can ask OnExecutorThread(): the constructor returns
  // only after the thread has started and published its id under the lock.
  std::unique_lock lock(mutex_);
  thread_ = std::thread([this] { Loop(); });
  cv_.wait(lock, [this] { return thread_id_ != std::thread::id(); });
}

Executor::~Executor() { Stop(); }

bool Executor::Post(Job job) {
  bool wake;
  {
    std::lock_guard lock(mutex_);
    if (ended_) return false;
    jobs_.push_back(std::move(job));
    wake = sleeps_until_ != Clock::time_point::min();
  }
  if (wake) cv_.notify_one();
  return true;
}

Executor::TimerId Executor::Schedule(Clock::time_point when, Job job) {
  bool wake;
  TimerId id;
  {
    std::lock_guard lock(mutex_);
    if (ended_) return TimerId{};
    id = TimerId{when, next_serial_++};
    timers_.emplace(std::make_pair(id.when, id.serial), std::move(job));
    wake = when < sleeps_until_;
  }
  if (wake) cv_.notify_one();
  return id;
}

bool Executor::Cancel(const TimerId& id) {
  if (id.serial == 0) return false;
  Job dropped;  // destroyed after the lock: a job's captures may be anything
  std::lock_guard lock(mutex_);
  const auto it = timers_.find(std::make_pair(id.when, id.serial));
  if (it == timers_.end()) return false;
  dropped = std::move(it->second);
  timers_.erase(it);
  return true;
}

void Executor::Stop() {
  {
    std::lock_guard lock(mutex_);
    if (ended_ && !thread_.joinable()) return;
    stopping_ = true;
  }
  if (OnExecutorThread()) {
    // Joining itself would throw in a destructor; the caller destroyed its Client from one of
    // that Client's own completions, which the header forbids. Nothing sane remains to be done.
    transport::Logger()->critical("framegraph::client::Client destroyed from its own executor thread (a completion)");
    std::abort();
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

std::size_t Executor::pending_timers() const {
  std::lock_guard lock(mutex_);
  return timers_.size();
}

void Executor::Loop() {
  std::unique_lock lock(mutex_);
  thread_id_ = std::this_thread::get_id();
  cv_.notify_all();  // the constructor waits for thread_id_
  for (;;) {
    sleeps_until_ = Clock::time_point::min();
    if (!jobs_.empty()) {
      Job job = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      RunGuarded(job);
      job = nullptr;  // its captures go before the lock is taken again
      lock.lock();
      continue;
    }
    if (stopping_) break;
    if (!timers_.empty() && timers_.begin()->first.first <= Clock::now()) {
      Job job = std::move(timers_.begin()->second);
      timers_.erase(timers_.begin());
      lock.unlock();
      RunGuarded(job);
      job = nullptr;
      lock.lock();
      continue;
    }
    if (timers_.empty()) {
      sleeps_until_ = Clock::time_point::max();
      cv_.wait(lock);
    } else {
      sleeps_until_ = timers_.begin()->first.first;
      cv_.wait_until(lock, sleeps_until_);
    }
  }
  // Stopped: the jobs have all run (a job posted meanwhile would have been run above); timers
  // that never ran are dropped, outside the lock.
  ended_ = true;
  std::map<std::pair<Clock::time_point, std::uint64_t>, Job> dropped;
  dropped.swap(timers_);
  lock.unlock();
}

}  // namespace framegraph::client::internal
