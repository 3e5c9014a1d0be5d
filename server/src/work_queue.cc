#include "framegraph/server/work_queue.h"

#include <algorithm>

#include "framegraph/transport/thread_priority.h"

namespace framegraph::server {

WorkQueue::WorkQueue(Options options, std::shared_ptr<spdlog::logger> log)
    : options_(options), log_(std::move(log)) {
  for (std::size_t i = 0; i < std::max<std::size_t>(options_.threads, 1); ++i) {
    threads_.emplace_back([this] { Work(); });
  }
}

WorkQueue::~WorkQueue() { Stop(); }

WorkQueue::Admission WorkQueue::Submit(const ClientId& client, std::size_t ops, Step step) {
  const std::size_t cost = std::max<std::size_t>(ops, 1);
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return Admission::kStopped;
    ClientQueue& q = clients_[client];
    if (q.ops + cost > options_.max_ops_per_client) {
      if (q.tasks.empty() && !q.busy) clients_.erase(client);
      return Admission::kClientFull;
    }
    if (ops_ + cost > options_.max_ops) {
      if (q.tasks.empty() && !q.busy) clients_.erase(client);
      return Admission::kQueueFull;
    }
    q.tasks.push_back(Task{next_task_id_++, cost, std::move(step)});
    q.ops += cost;
    ops_ += cost;
    if (!q.busy && !q.in_ring) {
      q.in_ring = true;
      ring_.push_back(client);
    }
  }
  cv_.notify_one();
  return Admission::kQueued;
}

void WorkQueue::Forget(const ClientId& client) {
  std::deque<Task> dropped;  // destroyed outside the lock
  {
    std::lock_guard lock(mutex_);
    auto it = clients_.find(client);
    if (it == clients_.end()) return;
    ClientQueue& q = it->second;
    dropped.swap(q.tasks);
    ops_ -= q.ops;
    q.ops = 0;
    if (q.in_ring) {
      ring_.erase(std::find(ring_.begin(), ring_.end(), client));
      q.in_ring = false;
    }
    if (!q.busy) clients_.erase(it);  // else the worker erases it when its step returns
  }
}

bool WorkQueue::HasWork(const ClientId& client) const {
  std::lock_guard lock(mutex_);
  auto it = clients_.find(client);
  return it != clients_.end() && (it->second.busy || !it->second.tasks.empty());
}

void WorkQueue::Stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  std::lock_guard lock(mutex_);
  clients_.clear();
  ring_.clear();
  ops_ = 0;
}

std::size_t WorkQueue::queued_ops() const {
  std::lock_guard lock(mutex_);
  return ops_;
}

std::size_t WorkQueue::queued_clients() const {
  std::lock_guard lock(mutex_);
  return clients_.size();
}

void WorkQueue::Work() {
  if (!transport::SetThisThreadNice(options_.nice)) log_->debug("worker: setpriority failed");
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stopping_ || !ring_.empty(); });
    if (stopping_) return;
    const ClientId client = ring_.front();
    ring_.pop_front();
    ClientQueue& q = clients_[client];
    q.in_ring = false;
    q.busy = true;
    // The task stays at the front while it runs, so Forget() during the step drops it too.
    Step step = q.tasks.front().step;
    const std::uint64_t task_id = q.tasks.front().id;
    const std::size_t before = q.tasks.front().ops;
    lock.unlock();
    std::size_t left = 0;
    try {
      left = step(options_.quantum);
    } catch (const std::exception& e) {
      log_->error("queued request failed: {}", e.what());
    } catch (...) {
      log_->error("queued request failed: unknown exception");
    }
    lock.lock();
    auto it = clients_.find(client);
    if (it == clients_.end()) continue;
    ClientQueue& after = it->second;
    after.busy = false;
    if (!after.tasks.empty() && after.tasks.front().id == task_id) {
      // Account what ran; a finished task leaves the queue. (Had Forget() dropped it meanwhile,
      // its ops were already given back.)
      const std::size_t done = left == 0 ? before : before - std::min(before, left);
      after.ops -= std::min(after.ops, done);
      ops_ -= std::min(ops_, done);
      if (left == 0) {
        after.tasks.pop_front();
      } else {
        after.tasks.front().ops = before - done;
      }
    }
    if (after.tasks.empty()) {
      clients_.erase(it);
    } else if (!after.in_ring) {
      after.in_ring = true;
      ring_.push_back(client);
    }
    // Between steps, the CPU goes to whatever else is runnable. The lower priority alone does not
    // do that promptly: the kernel lets a running task finish its time slice (milliseconds)
    // before a woken one (a normal client, the receive thread) gets the CPU, and the loaded p99
    // of the fairness run was those waits. A step is at most `quantum` ops, so yielding after
    // each one bounds the wait to about one step. With nothing else runnable it costs a system
    // call per step. After the accounting, not before: the step's reply is already sent, and
    // its client's next request must not find this one still counted against its cap.
    lock.unlock();
    std::this_thread::yield();
    lock.lock();
  }
}

// ---------------------------------------------------------------------------------------------
ClientShares::ClientShares(std::chrono::milliseconds window, double factor, std::uint32_t min_requests)
    : window_(window), factor_(factor), min_requests_(min_requests), window_end_(Clock::now() + window) {}

bool ClientShares::Count(const ClientId& client, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  if (now >= window_end_) Roll(now);
  Traffic& t = clients_[client];
  ++t.requests;
  return !t.over;
}

void ClientShares::Roll(Clock::time_point now) {
  std::size_t active = 0;
  std::uint64_t total = 0;
  for (const auto& [id, t] : clients_) {
    if (t.requests > 0) {
      ++active;
      total += t.requests;
    }
  }
  const double mean = active > 0 ? static_cast<double>(total) / static_cast<double>(active) : 0;
  const double limit = std::max(static_cast<double>(min_requests_), factor_ * mean);
  for (auto it = clients_.begin(); it != clients_.end();) {
    Traffic& t = it->second;
    if (t.requests == 0) {
      it = clients_.erase(it);  // silent for a whole window: forgotten
      continue;
    }
    t.over = active >= 2 && static_cast<double>(t.requests) > limit;
    t.requests = 0;
    ++it;
  }
  // Windows are aligned to when traffic comes, not to a wall grid.
  window_end_ = now + window_;
}

void ClientShares::Forget(const ClientId& client) {
  std::lock_guard lock(mutex_);
  clients_.erase(client);
}

std::size_t ClientShares::over() const {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const auto& [id, t] : clients_) n += t.over ? 1 : 0;
  return n;
}

}  // namespace framegraph::server
