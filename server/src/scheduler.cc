#include "framegraph/server/scheduler.h"

namespace framegraph::server {

Scheduler::Scheduler(std::shared_ptr<spdlog::logger> log) : log_(std::move(log)), thread_([this] { Run(); }) {}

Scheduler::~Scheduler() { Stop(); }

void Scheduler::At(Clock::time_point at, std::function<void()> fn) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    queue_.push(Item{at, next_id_++, std::move(fn)});
  }
  cv_.notify_one();
}

void Scheduler::Stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
  std::lock_guard lock(mutex_);
  queue_ = {};
}

std::size_t Scheduler::size() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

void Scheduler::Run() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    if (queue_.empty()) {
      cv_.wait(lock);
      continue;
    }
    // A copy: wait_until reads its deadline again after waking, and an At() meanwhile may have
    // reallocated the queue under a reference to top() (AddressSanitizer caught it).
    const Clock::time_point next_at = queue_.top().at;
    if (next_at > Clock::now()) {
      cv_.wait_until(lock, next_at);
      continue;
    }
    Item item = queue_.top();
    queue_.pop();
    lock.unlock();
    try {
      item.fn();
    } catch (const std::exception& e) {
      log_->error("scheduled task failed: {}", e.what());
    } catch (...) {
      log_->error("scheduled task failed: unknown exception");
    }
    lock.lock();
  }
}

}  // namespace framegraph::server
