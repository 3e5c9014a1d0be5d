#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

#include <spdlog/logger.h>

namespace framegraph::server {

/// A client, as the server's logic sees it: its reply reader's GUID in two halves (the transport's
/// Guid128 without the DDS headers).
struct ClientId {
  std::uint64_t hi = 0;
  std::uint64_t lo = 0;
  friend bool operator==(const ClientId&, const ClientId&) = default;
};
struct ClientIdHash {
  std::size_t operator()(const ClientId& c) const noexcept {
    return static_cast<std::size_t>(c.hi * 0x9E3779B97F4A7C15ull ^ c.lo);
  }
};

/// Queued request work, run on worker threads in steps, fairly between clients: each turn gives
/// one client one step of at most `quantum` ops, and clients take turns round-robin. So one
/// client's 4096-op batches cannot hold the workers while other clients' requests wait, and what
/// a client may queue is capped (ops per client and in total), which also bounds the memory a
/// burst can take.
///
/// Workers run at a lower CPU priority (Options::nice) and yield the CPU after every step: queued
/// work then gives way, within about one step, to the single requests answered on the receive
/// thread and to the clients waiting for them (a lower priority alone lets a step's thread keep
/// the CPU for the rest of its time slice, milliseconds).
///
/// Thread-safety: every method may be called from any thread. A step runs without the queue's
/// lock held. Non-copyable.
class WorkQueue {
 public:
  struct Options {
    std::size_t threads = 1;
    std::size_t max_ops = 262144;
    std::size_t max_ops_per_client = 16384;
    std::size_t quantum = 64;
    int nice = 10;
  };
  /// Runs up to `budget` ops of a task and returns how many are left (0: the task is done).
  using Step = std::function<std::size_t(std::size_t budget)>;
  enum class Admission { kQueued, kClientFull, kQueueFull, kStopped };

  WorkQueue(Options options, std::shared_ptr<spdlog::logger> log);
  ~WorkQueue();
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  /// Queues a task of `ops` ops for `client` (cost for the caps: max(ops, 1)).
  Admission Submit(const ClientId& client, std::size_t ops, Step step);
  /// Drops `client`'s queued tasks (a task already running finishes its step first).
  void Forget(const ClientId& client);
  /// Whether `client` has work queued or running (its next request should queue behind it).
  bool HasWork(const ClientId& client) const;
  /// Finishes the running steps, drops the rest; later Submit()s get kStopped. Idempotent.
  void Stop();

  std::size_t queued_ops() const;
  std::size_t queued_clients() const;
  const Options& options() const { return options_; }

 private:
  struct Task {
    std::uint64_t id;  // tells the running task from one submitted after a Forget()
    std::size_t ops;
    Step step;
  };
  struct ClientQueue {
    std::deque<Task> tasks;
    std::size_t ops = 0;
    bool busy = false;     // a worker is running one of its tasks
    bool in_ring = false;  // waiting for a turn
  };
  void Work();

  const Options options_;
  std::shared_ptr<spdlog::logger> log_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::unordered_map<ClientId, ClientQueue, ClientIdHash> clients_;
  std::deque<ClientId> ring_;  // clients with tasks, not busy, in turn order
  std::size_t ops_ = 0;
  std::uint64_t next_task_id_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

/// Whether a client is within its fair share of the receive thread, judged over short windows:
/// a client that sent more than `factor` times the mean of the clients active in the last window
/// (and more than `min_requests`), while at least two clients were active, is *over* for the next
/// window, and its requests queue on the WorkQueue instead of being answered on the receive
/// thread. A client alone is never over: it takes nobody's share.
///
/// Thread-safety: any thread. Memory: one entry per client active in the last two windows.
class ClientShares {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ClientShares(std::chrono::milliseconds window = std::chrono::milliseconds(100), double factor = 2.0,
                        std::uint32_t min_requests = 64);
  /// Counts one request of `client` at `now`; false when the client is over its share.
  bool Count(const ClientId& client, Clock::time_point now);
  void Forget(const ClientId& client);
  /// Clients over their share in the current window.
  std::size_t over() const;

 private:
  struct Traffic {
    std::uint32_t requests = 0;  // this window
    bool over = false;           // judged from the last window
  };
  void Roll(Clock::time_point now);

  const Clock::duration window_;
  const double factor_;
  const std::uint32_t min_requests_;
  mutable std::mutex mutex_;
  std::unordered_map<ClientId, Traffic, ClientIdHash> clients_;
  Clock::time_point window_end_;
};

}  // namespace framegraph::server
