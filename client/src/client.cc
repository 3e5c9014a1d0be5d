#include "framegraph/client/client.h"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <future>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include "framegraph.h"
#include "framegraph/transport/client_channel.h"
#include "framegraph/transport/wire_mapping.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"

namespace framegraph {
namespace {

using Clock = std::chrono::steady_clock;
using core::ServiceOp;
using core::ServiceResult;

// Pending-call states. The caller spins on kWaiting, then announces kSleeping and sleeps on a
// futex; the reply thread only makes the (costly) wake-up syscall when the caller sleeps.
constexpr std::uint32_t kWaiting = 0;
constexpr std::uint32_t kDone = 1;
constexpr std::uint32_t kSleeping = 2;

void FutexWait(std::atomic<std::uint32_t>* word, std::uint32_t expected, Clock::duration timeout) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  if (ns <= 0) return;
  timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), FUTEX_WAIT_PRIVATE, expected, &ts, nullptr, 0);
}
void FutexWakeAll(std::atomic<std::uint32_t>* word) {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr, nullptr, 0);
}

// Set while a completion callback runs on Cyclone's receive thread (Impl::OnReply).
thread_local bool t_delivering_replies = false;

core::Error TimeoutError(std::string what) {
  return core::Error{core::ErrorCode::kTimeout, std::move(what), core::ExtrapolationKind::kNone};
}

std::string Seconds(Clock::duration d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", std::chrono::duration<double>(d).count());
  return buf;
}

core::TransformQuery Query(const std::string& target, const std::string& source, core::TimePoint time) {
  return core::TransformQuery{target, source, time, std::nullopt};
}

/// The one result of a single-op call, as a core reply, or the error that stands for it.
const core::Reply& Single(const std::vector<ServiceResult>& results, core::Reply& storage) {
  if (results.size() != 1) {
    storage = core::Error{core::ErrorCode::kParse, "expected one result, got " + std::to_string(results.size()),
                          core::ExtrapolationKind::kNone};
    return storage;
  }
  if (const auto* reply = std::get_if<core::Reply>(&results.front())) return *reply;
  storage = core::Error{core::ErrorCode::kParse, "unexpected result type", core::ExtrapolationKind::kNone};
  return storage;
}

/// The one result of a single-op call as T (a service result type), or its error.
template <typename T>
core::Result<T> SingleAs(const std::vector<ServiceResult>& results) {
  if (results.size() == 1) {
    if (const auto* v = std::get_if<T>(&results.front())) return *v;
    if (const core::Error* e = core::ErrorOf(results.front())) return *e;
  }
  return core::Error{core::ErrorCode::kParse, "unexpected result", core::ExtrapolationKind::kNone};
}

template <typename T>
core::Result<T> As(const core::Reply& reply) {
  if (const auto* e = std::get_if<core::Error>(&reply)) return *e;
  if (const auto* v = std::get_if<T>(&reply)) return *v;
  return core::Error{core::ErrorCode::kParse, "unexpected reply type", core::ExtrapolationKind::kNone};
}

core::Result<core::StampedTransform> AsStamped(const std::vector<ServiceResult>& results) {
  core::Reply storage;
  core::Result<core::LookupReply> r = As<core::LookupReply>(Single(results, storage));
  if (!r) return std::move(r).error();
  return r->transform;
}

core::Status AsStatus(const std::vector<ServiceResult>& results) {
  if (results.size() != 1) {
    return core::Error{core::ErrorCode::kParse, "expected one result, got " + std::to_string(results.size()),
                       core::ExtrapolationKind::kNone};
  }
  if (const core::Error* e = core::ErrorOf(results.front())) return *e;
  return core::Ok{};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
class Client::Impl {
 public:
  explicit Impl(const ClientOptions& options);
  ~Impl();
  /// Stops the client: fails what is pending, ends the reaper and the channel. Idempotent. Runs
  /// from ~Client while the Impl is whole, so a completion that calls into the Client meanwhile
  /// finds it intact (and its new call fails at once, see CallAsync).
  void Close();

  std::vector<ServiceResult> Call(std::vector<ServiceOp> ops, Duration timeout);
  void CallAsync(std::vector<ServiceOp> ops, Duration timeout, ResultsCallback done);

  ClientOptions options_;
  /// Set by any reply; cleared by a timeout. Until set, calls first probe with pings.
  std::atomic<bool> confirmed_{false};
  transport::Participant participant_;
  std::atomic<std::uint64_t> late_{0};
  std::atomic<std::uint64_t> throttled_{0};

 private:
  struct Pending {
    std::atomic<std::uint32_t> state{kWaiting};
    std::vector<ServiceResult> results;
    // Async calls only; empty for synchronous ones.
    ResultsCallback done;
    bool async = false;
    Clock::time_point deadline;
    std::uint64_t seq = 0;
    std::size_t op_count = 0;
  };

  void OnReply(const framegraph_wire_Reply& reply);
  /// Registers a pending call and sends it; false (and no registration) when it could not be sent.
  bool Send(const std::shared_ptr<Pending>& p, const std::vector<ServiceOp>& ops, Clock::time_point deadline,
            core::Error* error);
  /// One non-blocking write of the request; false while Cyclone throttles the writer.
  bool WriteRequest(std::uint64_t seq, const std::vector<ServiceOp>& ops);
  /// WriteRequest every 200 µs until it goes through (true) or `deadline` passes (false).
  bool WriteRequestUntil(std::uint64_t seq, const std::vector<ServiceOp>& ops, Clock::time_point deadline);
  std::vector<ServiceResult> Fail(const core::Error& e, std::size_t n) const;
  void Reap();
  /// Runs `job` on the reaper thread. Used (1) to complete an async call that failed before it
  /// was sent: a callback never runs inside the CallAsync that started it (a caller holding its
  /// own lock, or a callback chain against a dead server, would otherwise deadlock or recurse);
  /// and (2) to retry a throttled send that a completion callback started (see Send).
  void RunOnReaper(std::function<void()> job);
  /// Sends `ops` and waits for the reply until `deadline` (spin, then futex).
  std::vector<ServiceResult> SendAndWait(const std::vector<ServiceOp>& ops, Clock::time_point start,
                                         Clock::time_point deadline);
  /// A server reader that has not yet matched this client's request writer drops its first
  /// requests, which the writer's next heartbeat (~100 ms) recovers. Side-effect-free pings with
  /// 10 ms timeouts find the moment the path works, so a fresh client's first real call does not
  /// pay that heartbeat.
  void Probe(Clock::time_point deadline);

  std::atomic<std::uint64_t> next_seq_{1};
  std::atomic<std::int64_t> rtt_ewma_ns_{0};  // recent synchronous round trips, for the spin decision
  std::mutex mutex_;
  std::unordered_map<std::uint64_t, std::shared_ptr<Pending>> pending_;
  std::size_t async_pending_ = 0;
  // When the reaper next wakes for the timeout scan (mutex_): the earliest async deadline it knows
  // of, or max() while no async call is outstanding. Send wakes it only for a call due earlier.
  Clock::time_point reaper_wakes_at_ = Clock::time_point::max();

  std::mutex reaper_mutex_;
  std::condition_variable reaper_cv_;
  bool stopping_ = false;
  // Work queued for the reaper thread by RunOnReaper (reaper_mutex_).
  std::vector<std::function<void()>> jobs_;

  // Async calls made before the server path is confirmed start on threads of their own
  // (CallAsync); closing_ makes them give up, and the destructor waits until starters_ is 0.
  std::atomic<bool> closing_{false};
  std::mutex starters_mutex_;
  std::condition_variable starters_cv_;
  int starters_ = 0;

 public:
  std::unique_ptr<transport::ClientChannel> channel_;

 private:
  std::thread reaper_;
};

Client::Impl::Impl(const ClientOptions& options)
    : options_(options), participant_(static_cast<dds_domainid_t>(options.domain_id), options.cyclone_config) {
  channel_ = std::make_unique<transport::ClientChannel>(participant_.get(),
                                                        [this](const framegraph_wire_Reply& r) { OnReply(r); });
  reaper_ = std::thread([this] { Reap(); });
}

Client::Impl::~Impl() { Close(); }

void Client::Impl::Close() {
  if (closing_.exchange(true, std::memory_order_acq_rel)) return;
  {
    // Each starter ends within one probe ping (10 ms) once closing_ is set.
    std::unique_lock lock(starters_mutex_);
    starters_cv_.wait(lock, [this] { return starters_ == 0; });
  }
  {
    std::lock_guard lock(reaper_mutex_);
    stopping_ = true;
  }
  reaper_cv_.notify_all();
  reaper_.join();  // it runs the queued completions before it returns
  channel_.reset();  // no more replies after this
  std::unordered_map<std::uint64_t, std::shared_ptr<Pending>> left;
  {
    std::lock_guard lock(mutex_);
    left.swap(pending_);
  }
  for (auto& [seq, p] : left) {
    if (p->async) p->done(Fail(TimeoutError("client destroyed before the reply arrived"), p->op_count));
  }
}

std::vector<ServiceResult> Client::Impl::Fail(const core::Error& e, std::size_t n) const {
  return std::vector<ServiceResult>(std::max<std::size_t>(n, 1), ServiceResult(core::Reply(e)));
}

void Client::Impl::OnReply(const framegraph_wire_Reply& reply) {
  std::shared_ptr<Pending> p;
  {
    std::lock_guard lock(mutex_);
    confirmed_.store(true, std::memory_order_release);
    auto it = pending_.find(reply.seq);
    if (it == pending_.end()) {
      // A probe ping's answer after its 10 ms is expected; anything else is a late reply.
      const bool pong = reply.results._length == 1 &&
                        reply.results._buffer[0]._d == static_cast<std::uint32_t>(transport::ResultShape::kPong);
      if (!pong) late_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    p = std::move(it->second);
    pending_.erase(it);
    if (p->async) --async_pending_;
  }
  std::vector<ServiceResult> results;
  results.reserve(reply.results._length);
  for (std::uint32_t i = 0; i < reply.results._length; ++i) results.push_back(transport::FromWire(reply.results._buffer[i]));
  if (p->async) {
    struct Delivering {  // reset even if the callback throws
      Delivering() { t_delivering_replies = true; }
      ~Delivering() { t_delivering_replies = false; }
    } delivering;
    p->done(std::move(results));
    return;
  }
  p->results = std::move(results);
  if (p->state.exchange(kDone, std::memory_order_acq_rel) == kSleeping) FutexWakeAll(&p->state);
}

bool Client::Impl::Send(const std::shared_ptr<Pending>& p, const std::vector<ServiceOp>& ops,
                        Clock::time_point deadline, core::Error* error) {
  if (!channel_->Connected() && !channel_->WaitConnected(deadline - Clock::now())) {
    *error = TimeoutError("no framegraph server matched on domain " + std::to_string(options_.domain_id) +
                          " before the call's deadline (is framegraphd running?)");
    return false;
  }
  if (core::Status s = transport::CheckWireLimits(ops); !s) {
    *error = std::move(s).error();
    return false;
  }
  if (ops.size() > transport::kMaxBatchOps) {
    *error = core::InvalidArgument("batch of " + std::to_string(ops.size()) + " ops exceeds the limit of " +
                                   std::to_string(transport::kMaxBatchOps));
    return false;
  }
  p->seq = next_seq_.fetch_add(1, std::memory_order_relaxed);
  p->deadline = deadline;
  p->op_count = ops.size();
  bool wake_reaper = false;
  {
    std::lock_guard lock(mutex_);
    pending_[p->seq] = p;
    if (p->async) {
      ++async_pending_;
      // The reaper sleeps until the earliest deadline it knows of, so only a call due before that
      // wakes it: with one timeout for every call, that is the first call after an idle spell.
      // Waking it on every call cost a futex syscall and a context switch per async request.
      if (deadline < reaper_wakes_at_) {
        reaper_wakes_at_ = deadline;
        wake_reaper = true;
      }
    }
  }
  if (wake_reaper) {
    // Taking reaper_mutex_ orders this after the reaper read reaper_wakes_at_ or after it is
    // waiting (it holds reaper_mutex_ in between), so the notify is never lost.
    { std::lock_guard reaper_lock(reaper_mutex_); }
    reaper_cv_.notify_one();
  }
  try {
    if (WriteRequest(p->seq, ops)) return true;
    if (t_delivering_replies) {
      // Throttled on Cyclone's receive thread: the acknowledgements that end the throttling can
      // only arrive once this thread returns, so waiting here would stall every reply (and
      // blocking in dds_write did, for the writer's whole max_blocking_time). The reaper thread
      // retries until the deadline; its timeout scan fails the call if that passes.
      RunOnReaper([this, p, ops, deadline] {
        try {
          WriteRequestUntil(p->seq, ops, deadline);
        } catch (const std::exception&) {
          // The timeout scan fails the call at its deadline.
        }
      });
      return true;
    }
    if (!WriteRequestUntil(p->seq, ops, deadline)) {
      throw std::runtime_error("the request writer stayed throttled (server not acknowledging) until the deadline");
    }
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex_);
    if (pending_.erase(p->seq) != 0 && p->async) --async_pending_;
    *error = core::Error{core::ErrorCode::kTimeout, std::string("could not send the request: ") + e.what(),
                         core::ExtrapolationKind::kNone};
    return false;
  }
  return true;
}

bool Client::Impl::WriteRequest(std::uint64_t seq, const std::vector<ServiceOp>& ops) {
  transport::WireRequest wire(channel_->id(), seq, ops);
  if (channel_->TrySend(wire.get())) return true;
  throttled_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

bool Client::Impl::WriteRequestUntil(std::uint64_t seq, const std::vector<ServiceOp>& ops,
                                     Clock::time_point deadline) {
  while (!WriteRequest(seq, ops)) {
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

void Client::Impl::Probe(Clock::time_point deadline) {
  std::vector<ServiceOp> ping;
  ping.emplace_back(core::PingOp{});
  while (!confirmed_.load(std::memory_order_acquire) && !closing_.load(std::memory_order_acquire) &&
         Clock::now() < deadline) {
    const auto now = Clock::now();
    auto r = SendAndWait(ping, now, std::min(deadline, now + std::chrono::milliseconds(10)));
    if (r.size() == 1 && !core::IsError(r[0])) return;
    if (!channel_->Connected()) return;  // SendAndWait already waited for matching until deadline
  }
}

std::vector<ServiceResult> Client::Impl::Call(std::vector<ServiceOp> ops, Duration timeout) {
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + std::chrono::duration_cast<Clock::duration>(timeout);
  if (!confirmed_.load(std::memory_order_acquire)) Probe(deadline);
  std::vector<ServiceResult> results = SendAndWait(ops, start, deadline);
  return results;
}

std::vector<ServiceResult> Client::Impl::SendAndWait(const std::vector<ServiceOp>& ops, Clock::time_point start,
                                                     Clock::time_point deadline) {
  auto p = std::make_shared<Pending>();
  core::Error error;
  if (!Send(p, ops, deadline, &error)) return Fail(error, ops.size());

  // Spin briefly: the reply usually arrives within one DDS round trip. Only while recent round
  // trips have fit in the spin budget, though: under load (many clients queued on the server)
  // replies take milliseconds, and a spinning caller then only steals the core that the server
  // and Cyclone's receive threads need (16 client processes on 2 cores: 2.2x the throughput
  // without the spin).
  const auto rtt_ns = rtt_ewma_ns_.load(std::memory_order_relaxed);
  if (rtt_ns < std::chrono::duration_cast<std::chrono::nanoseconds>(options_.spin).count()) {
    const Clock::time_point spin_until = std::min(deadline, Clock::now() + options_.spin);
    while (p->state.load(std::memory_order_acquire) != kDone) {
      if (Clock::now() >= spin_until) break;
      // Yield rather than pause: on 2 cores the thread that delivers our reply (Cyclone's receive
      // thread) may be queued behind us on this very core. Measured with framegraph-service-bench:
      // p99 71-80 µs with yield against 150-170 µs with a pause loop, p50 unchanged.
      std::this_thread::yield();
    }
  }
  std::uint32_t expected = kWaiting;
  if (p->state.load(std::memory_order_acquire) != kDone &&
      p->state.compare_exchange_strong(expected, kSleeping, std::memory_order_acq_rel)) {
    for (;;) {
      const auto now = Clock::now();
      if (p->state.load(std::memory_order_acquire) == kDone || now >= deadline) break;
      FutexWait(&p->state, kSleeping, deadline - now);
    }
  }
  if (p->state.load(std::memory_order_acquire) != kDone) {
    bool removed;
    {
      std::lock_guard lock(mutex_);
      removed = pending_.erase(p->seq) != 0;
    }
    if (removed) {
      confirmed_.store(false, std::memory_order_release);
      return Fail(TimeoutError("no reply from framegraphd within " + Seconds(deadline - start) + " s (request " +
                               std::to_string(p->seq) + " on domain " + std::to_string(options_.domain_id) +
                               "; the server may be down or restarting)"),
                  ops.size());
    }
    // The reply is being delivered right now: wait for it to land.
    while (p->state.load(std::memory_order_acquire) != kDone) std::this_thread::yield();
  }
  // Round-trip EWMA (weight 1/8) for the spin decision; racy updates from concurrent calls are fine.
  const auto rtt = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
  // Each sample is capped at twice the spin budget, so one stall (a page fault, a descheduled
  // server) does not switch spinning off for the next dozen calls.
  const auto cap = 2 * std::chrono::duration_cast<std::chrono::nanoseconds>(options_.spin).count();
  const auto sample = std::min<std::int64_t>(rtt, cap);
  rtt_ewma_ns_.store(rtt_ns + (sample - rtt_ns) / 8, std::memory_order_relaxed);
  return std::move(p->results);
}

void Client::Impl::CallAsync(std::vector<ServiceOp> ops, Duration timeout, ResultsCallback done) {
  const Clock::time_point deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(timeout);
  if (closing_.load(std::memory_order_acquire)) {
    // Started from a completion while the Client is being destroyed: the reaper may be gone and
    // the channel about to be, so this one completes at once.
    done(Fail(TimeoutError("client destroyed before the call was sent"), ops.size()));
    return;
  }
  auto p = std::make_shared<Pending>();
  p->async = true;
  p->done = std::move(done);
  // Matching may take a while after start: do not block the caller for it.
  if (!channel_->Connected() || !confirmed_.load(std::memory_order_acquire)) {
    auto ops_ptr = std::make_shared<std::vector<ServiceOp>>(std::move(ops));
    {
      std::lock_guard lock(starters_mutex_);
      ++starters_;
    }
    // Detached, but counted: the destructor waits for every starter before it frees the channel.
    std::thread([this, p, ops_ptr, deadline] {
      while (!closing_.load(std::memory_order_acquire) && !channel_->Connected() && Clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      Probe(deadline);
      core::Error error;
      if (closing_.load(std::memory_order_acquire)) {
        p->done(Fail(TimeoutError("client destroyed before the call was sent"), ops_ptr->size()));
      } else if (!Send(p, *ops_ptr, deadline, &error)) {
        p->done(Fail(error, ops_ptr->size()));
      }
      std::lock_guard lock(starters_mutex_);
      if (--starters_ == 0) starters_cv_.notify_all();
    }).detach();
    return;
  }
  core::Error error;
  if (!Send(p, ops, deadline, &error)) {
    RunOnReaper([this, p, results = Fail(error, ops.size())]() mutable { p->done(std::move(results)); });
  }
}

void Client::Impl::RunOnReaper(std::function<void()> job) {
  {
    std::lock_guard lock(reaper_mutex_);
    jobs_.push_back(std::move(job));
  }
  reaper_cv_.notify_one();
}

void Client::Impl::Reap() {
  std::unique_lock lock(reaper_mutex_);
  for (;;) {
    // Jobs run without reaper_mutex_: a callback may start another call, which may take it.
    if (!jobs_.empty()) {
      auto ready = std::move(jobs_);
      jobs_.clear();
      lock.unlock();
      for (auto& job : ready) job();
      lock.lock();
      continue;
    }
    if (stopping_) return;
    Clock::time_point wake_at;
    {
      std::lock_guard plock(mutex_);
      wake_at = reaper_wakes_at_;
    }
    // Sleeps until the earliest known deadline, a job, or a call due earlier than that (Send).
    // It used to poll every 5 ms while async calls were outstanding: 200 wake-ups a second per
    // client, 12,800 for 64 pipelined clients, each a futex syscall and a context switch.
    if (wake_at == Clock::time_point::max()) {
      reaper_cv_.wait(lock);
    } else {
      reaper_cv_.wait_until(lock, wake_at);
    }
    std::vector<std::shared_ptr<Pending>> expired;
    {
      std::lock_guard plock(mutex_);
      const auto now = Clock::now();
      Clock::time_point earliest = Clock::time_point::max();
      if (async_pending_ != 0) {
        for (auto it = pending_.begin(); it != pending_.end();) {
          if (it->second->async && it->second->deadline <= now) {
            expired.push_back(std::move(it->second));
            it = pending_.erase(it);
            --async_pending_;
          } else {
            if (it->second->async) earliest = std::min(earliest, it->second->deadline);
            ++it;
          }
        }
      }
      reaper_wakes_at_ = earliest;
    }
    if (expired.empty()) continue;
    lock.unlock();
    for (auto& p : expired) {
      p->done(Fail(TimeoutError("no reply from framegraphd before the deadline (request " + std::to_string(p->seq) +
                                "; the server may be down or restarting)"),
                   p->op_count));
    }
    lock.lock();
  }
}

// ---------------------------------------------------------------------------------------------
Client::Client(ClientOptions options) : options_(options), impl_(std::make_unique<Impl>(options_)) {}
Client::~Client() { impl_->Close(); }

std::vector<ServiceResult> Client::Call(std::vector<ServiceOp> ops, Duration timeout) {
  return impl_->Call(std::move(ops), timeout);
}
std::future<std::vector<ServiceResult>> Client::CallAsync(std::vector<ServiceOp> ops, Duration timeout) {
  // std::function needs a copyable callable, hence the shared promise.
  auto promise = std::make_shared<std::promise<std::vector<ServiceResult>>>();
  auto future = promise->get_future();
  impl_->CallAsync(std::move(ops), timeout,
                   [promise](std::vector<ServiceResult> results) { promise->set_value(std::move(results)); });
  return future;
}
void Client::CallAsync(std::vector<ServiceOp> ops, Duration timeout, ResultsCallback done) {
  impl_->CallAsync(std::move(ops), timeout, std::move(done));
}

bool Client::WaitForServer(Duration timeout) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(timeout);
  if (!impl_->channel_->WaitConnected(timeout)) return false;
  // Matched is not answered: the server parks our first reply until it has matched our reader.
  while (Clock::now() < deadline) {
    const auto left = std::min<Clock::duration>(deadline - Clock::now(), std::chrono::milliseconds(500));
    std::vector<ServiceOp> ops;
    ops.emplace_back(core::PingOp{});
    auto r = Call(std::move(ops), left);
    if (r.size() == 1 && !core::IsError(r[0])) return true;
  }
  return false;
}

namespace {
std::vector<ServiceOp> One(core::Request r) {
  std::vector<ServiceOp> ops;
  ops.emplace_back(std::move(r));
  return ops;
}
std::vector<ServiceOp> One(ServiceOp op) {
  std::vector<ServiceOp> ops;
  ops.push_back(std::move(op));
  return ops;
}
}  // namespace

Client::StampedResult Client::Lookup(const std::string& target, const std::string& source, core::TimePoint time) {
  return Lookup(target, source, time, options_.default_timeout);
}

Client::StampedResult Client::Lookup(const std::string& target, const std::string& source, core::TimePoint time,
                                     Duration timeout) {
  return AsStamped(Call(One(core::Request(core::LookupRequest{Query(target, source, time)})), timeout));
}

Client::StampedResult Client::Lookup(const std::string& target, core::TimePoint target_time, const std::string& source,
                                     core::TimePoint source_time, const std::string& fixed, Duration timeout) {
  core::TransformQuery q{target, source, target_time, core::TimeTravel{source_time, fixed}};
  return AsStamped(Call(One(core::Request(core::LookupRequest{q})), timeout));
}

std::future<Client::StampedResult> Client::LookupAsync(const std::string& target, const std::string& source,
                                                       core::TimePoint time, Duration timeout) {
  auto f = CallAsync(One(core::Request(core::LookupRequest{Query(target, source, time)})), timeout);
  return std::async(std::launch::deferred, [f = std::move(f)]() mutable { return AsStamped(f.get()); });
}
void Client::LookupAsync(const std::string& target, const std::string& source, core::TimePoint time,
                         Duration timeout, std::function<void(StampedResult)> done) {
  CallAsync(One(core::Request(core::LookupRequest{Query(target, source, time)})), timeout,
            [done = std::move(done)](std::vector<ServiceResult> results) { done(AsStamped(results)); });
}

core::Result<core::CanTransformReply> Client::CanTransform(const std::string& target, const std::string& source,
                                                           core::TimePoint time, Duration timeout) {
  auto results = Call(One(core::Request(core::CanTransformRequest{Query(target, source, time)})), timeout);
  core::Reply storage;
  return As<core::CanTransformReply>(Single(results, storage));
}

std::future<core::Result<core::CanTransformReply>> Client::CanTransformAsync(const std::string& target,
                                                                             const std::string& source,
                                                                             core::TimePoint time, Duration timeout) {
  auto f = CallAsync(One(core::Request(core::CanTransformRequest{Query(target, source, time)})), timeout);
  return std::async(std::launch::deferred, [f = std::move(f)]() mutable {
    auto results = f.get();
    core::Reply storage;
    return As<core::CanTransformReply>(Single(results, storage));
  });
}

Client::StampedResult Client::WaitForTransform(const std::string& target, const std::string& source,
                                               core::TimePoint time, Duration timeout) {
  // The server times the wait; the client allows it a little longer to hear the answer.
  return AsStamped(Call(One(ServiceOp(core::WaitOp{Query(target, source, time), timeout})),
                        timeout + std::chrono::milliseconds(500)));
}

std::future<Client::StampedResult> Client::WaitForTransformAsync(const std::string& target, const std::string& source,
                                                                 core::TimePoint time, Duration timeout) {
  auto f = CallAsync(One(ServiceOp(core::WaitOp{Query(target, source, time), timeout})),
                     timeout + std::chrono::milliseconds(500));
  return std::async(std::launch::deferred, [f = std::move(f)]() mutable { return AsStamped(f.get()); });
}

core::SetRequest MakeSet(const std::string& parent, const std::string& child, core::TimePoint stamp,
                         const core::RigidTransform& X_PC, bool is_static) {
  core::SetRequest s;
  s.parent = parent;
  s.child = child;
  s.stamp = stamp;
  s.is_static = is_static;
  s.p_PoCo_P = X_PC.translation();
  const Eigen::Quaterniond& q = X_PC.rotation().quaternion();
  s.q_PC = {q.w(), q.x(), q.y(), q.z()};
  return s;
}

core::Status Client::Set(const std::string& parent, const std::string& child, core::TimePoint stamp,
                         const core::RigidTransform& X_PC, bool is_static, Duration timeout) {
  return AsStatus(Call(One(core::Request(MakeSet(parent, child, stamp, X_PC, is_static))), timeout));
}

core::Result<Eigen::Vector3d> Client::TransformPoint(const std::string& target, const std::string& source,
                                                     core::TimePoint time, const Eigen::Vector3d& p_SQ,
                                                     Duration timeout) {
  auto results = Call(One(core::Request(core::TransformPointRequest{Query(target, source, time), p_SQ})), timeout);
  core::Reply storage;
  auto r = As<core::TransformPointReply>(Single(results, storage));
  if (!r) return std::move(r).error();
  if (const auto* p = std::get_if<Eigen::Vector3d>(&r->output)) return *p;
  return core::Error{core::ErrorCode::kParse, "expected a point", core::ExtrapolationKind::kNone};
}

core::Result<core::PoseOutput> Client::TransformPose(const std::string& target, const std::string& source,
                                                     core::TimePoint time, const core::PoseInput& X_SQ,
                                                     Duration timeout) {
  auto results = Call(One(core::Request(core::TransformPointRequest{Query(target, source, time), X_SQ})), timeout);
  core::Reply storage;
  auto r = As<core::TransformPointReply>(Single(results, storage));
  if (!r) return std::move(r).error();
  if (const auto* p = std::get_if<core::PoseOutput>(&r->output)) return *p;
  return core::Error{core::ErrorCode::kParse, "expected a pose", core::ExtrapolationKind::kNone};
}

core::Result<core::ConvertReply> Client::Convert(const core::ConvertRequest& request, Duration timeout) {
  auto results = Call(One(core::Request(request)), timeout);
  core::Reply storage;
  return As<core::ConvertReply>(Single(results, storage));
}

core::Result<std::vector<core::FrameInfo>> Client::ListFrames(Duration timeout) {
  auto results = Call(One(core::Request(core::FramesRequest{})), timeout);
  core::Reply storage;
  auto r = As<core::FramesReply>(Single(results, storage));
  if (!r) return std::move(r).error();
  return std::move(r->frames);
}

core::Result<std::string> Client::Graph(Duration timeout) {
  core::Result<core::GraphResult> r = SingleAs<core::GraphResult>(Call(One(ServiceOp(core::GraphOp{})), timeout));
  if (!r) return std::move(r).error();
  return std::move(r->dot);
}

core::Result<core::StatsSnapshot> Client::Stats(Duration timeout) {
  core::Result<core::StatsResult> r = SingleAs<core::StatsResult>(Call(One(ServiceOp(core::StatsOp{})), timeout));
  if (!r) return std::move(r).error();
  return std::move(r->stats);
}

core::Reply Client::Execute(const core::Request& request, Duration timeout) {
  auto results = Call(One(request), timeout);
  core::Reply storage;
  return Single(results, storage);
}

std::vector<core::Reply> Client::Batch(const std::vector<core::Request>& requests, Duration timeout) {
  std::vector<ServiceOp> ops;
  ops.reserve(requests.size());
  for (const auto& r : requests) ops.emplace_back(r);
  auto results = Call(std::move(ops), timeout);
  std::vector<core::Reply> replies;
  replies.reserve(results.size());
  for (auto& r : results) {
    if (auto* reply = std::get_if<core::Reply>(&r)) {
      replies.push_back(std::move(*reply));
    } else {
      replies.push_back(core::Error{core::ErrorCode::kParse, "unexpected result type", core::ExtrapolationKind::kNone});
    }
  }
  replies.resize(requests.size(), core::Reply(core::Error{core::ErrorCode::kParse, "missing reply",
                                                          core::ExtrapolationKind::kNone}));
  return replies;
}

core::Status Client::CreatePoseStream(const std::string& name, const std::string& target, const std::string& source,
                                      double rate_hz, Duration timeout) {
  return AsStatus(Call(One(ServiceOp(core::CreateStreamOp{name, target, source, rate_hz})), timeout));
}

core::Status Client::DeletePoseStream(const std::string& name, Duration timeout) {
  return AsStatus(Call(One(ServiceOp(core::DeleteStreamOp{name})), timeout));
}

transport::Guid128 Client::id() const { return impl_->channel_->id(); }
std::uint64_t Client::foreign_replies() const { return impl_->channel_->foreign_replies(); }
std::uint64_t Client::late_replies() const { return impl_->late_.load(); }
std::uint64_t Client::throttled_sends() const { return impl_->throttled_.load(); }
dds_entity_t Client::participant() const { return impl_->participant_.get(); }

// ---- pose subscription ---------------------------------------------------------------------
namespace {

class PoseSubscriptionImpl final : public PoseSubscription {
 public:
  PoseSubscriptionImpl(dds_entity_t participant, std::string name, std::function<void(const PoseUpdate&)> callback)
      : name_(std::move(name)), callback_(std::move(callback)) {
    topic_ = transport::CreateTopic(participant, &framegraph_wire_PoseSample_desc, transport::kPoseTopic);
    dds_topic_filter filter{};
    filter.mode = DDS_TOPIC_FILTER_SAMPLE_ARG;
    filter.f.sample_arg = &PoseSubscriptionImpl::Filter;
    filter.arg = this;
    transport::CheckDds(dds_set_topic_filter_extended(topic_.get(), &filter), "dds_set_topic_filter_extended");
    transport::Listener listener(this);
    dds_lset_data_available_arg(listener.get(), &PoseSubscriptionImpl::OnData, this, true);
    reader_ = transport::Entity(
        dds_create_reader(participant, topic_.get(), transport::PoseReaderQos().get(), listener.get()),
        "dds_create_reader(pose)");
  }
  ~PoseSubscriptionImpl() override {
    reader_.reset();
    topic_.reset();
  }
  std::uint64_t received() const override { return received_.load(); }

 private:
  static bool Filter(const void* sample, void* arg) {
    const auto* self = static_cast<const PoseSubscriptionImpl*>(arg);
    const auto* s = static_cast<const framegraph_wire_PoseSample*>(sample);
    return self->name_ == transport::StreamNameOf(*s);
  }
  static void OnData(dds_entity_t reader, void* arg) {
    auto* self = static_cast<PoseSubscriptionImpl*>(arg);
    try {
      transport::TakeEach<framegraph_wire_PoseSample, 8>(reader, [self](const framegraph_wire_PoseSample& s) {
        const core::PoseStreamSample u = transport::FromWire(s);
        self->received_.fetch_add(1);
        self->callback_(u);
      });
    } catch (const std::exception& e) {
      transport::Logger()->error("pose callback failed: {}", e.what());
    } catch (...) {
      transport::Logger()->error("pose callback failed");
    }
  }

  std::string name_;
  std::function<void(const PoseUpdate&)> callback_;
  std::atomic<std::uint64_t> received_{0};
  transport::Entity topic_;
  transport::Entity reader_;
};

}  // namespace

std::unique_ptr<PoseSubscription> Client::SubscribePose(const std::string& name,
                                                        std::function<void(const PoseUpdate&)> callback) {
  return std::make_unique<PoseSubscriptionImpl>(impl_->participant_.get(), name, std::move(callback));
}

// ---- broadcasters --------------------------------------------------------------------------
class Broadcaster::Impl {
 public:
  Impl(dds_entity_t participant, std::string authority, const BroadcasterQos& qos)
      : authority_(std::move(authority)) {
    if (qos.history_depth < 0) throw std::invalid_argument("BroadcasterQos: negative history_depth");
    if (qos.max_blocking.count() < 0) throw std::invalid_argument("BroadcasterQos: negative max_blocking");
    // The framegraph/tf writer QoS with the caller's history and blocking time.
    transport::Qos writer_qos = transport::TfWriterQos();
    writer_qos.Reliable(DDS_MSECS(qos.max_blocking.count()));
    if (qos.history_depth > 0) {
      writer_qos.KeepLast(qos.history_depth);
    } else {
      writer_qos.KeepAll();
    }
    topic_ = transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfTopic);
    writer_ = transport::Entity(dds_create_writer(participant, topic_.get(), writer_qos.get(), nullptr),
                                "dds_create_writer(tf)");
  }
  std::string authority_;
  transport::Entity topic_;
  transport::Entity writer_;
};

Broadcaster::Broadcaster(Client& client, std::string authority, BroadcasterQos qos)
    : impl_(std::make_unique<Impl>(client.participant(), std::move(authority), qos)) {}
Broadcaster::~Broadcaster() = default;

void Broadcaster::SendTransforms(const std::vector<core::SetRequest>& transforms) {
  transport::WireTransformBatch wire(impl_->authority_, transforms);
  transport::CheckDds(dds_write(impl_->writer_.get(), &wire.get()), "dds_write(tf)");
}

void Broadcaster::SendTransform(const std::string& parent, const std::string& child, core::TimePoint stamp,
                                const core::RigidTransform& X_PC) {
  SendTransforms({MakeSet(parent, child, stamp, X_PC, false)});
}

bool Broadcaster::Matched() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(impl_->writer_.get(), &st) < 0) return false;
  return st.current_count > 0;
}

class StaticBroadcaster::Impl {
 public:
  Impl(dds_entity_t participant, std::string authority) : authority_(std::move(authority)) {
    topic_ = transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfStaticTopic);
    writer_ = transport::Entity(
        dds_create_writer(participant, topic_.get(), transport::TfStaticWriterQos().get(), nullptr),
        "dds_create_writer(tf_static)");
  }
  std::string authority_;
  std::mutex mutex_;
  std::map<std::string, core::SetRequest> by_child_;
  transport::Entity topic_;
  transport::Entity writer_;
};

StaticBroadcaster::StaticBroadcaster(Client& client, std::string authority)
    : impl_(std::make_unique<Impl>(client.participant(), std::move(authority))) {}
StaticBroadcaster::~StaticBroadcaster() = default;

void StaticBroadcaster::SendTransforms(const std::vector<core::SetRequest>& transforms) {
  std::lock_guard lock(impl_->mutex_);
  for (const auto& t : transforms) {
    core::SetRequest s = t;
    s.is_static = true;
    impl_->by_child_[s.child] = std::move(s);
  }
  std::vector<core::SetRequest> all;
  all.reserve(impl_->by_child_.size());
  for (const auto& [child, s] : impl_->by_child_) all.push_back(s);
  transport::WireTransformBatch wire(impl_->authority_, all);
  transport::CheckDds(dds_write(impl_->writer_.get(), &wire.get()), "dds_write(tf_static)");
}

void StaticBroadcaster::SendTransform(const std::string& parent, const std::string& child,
                                      const core::RigidTransform& X_PC) {
  SendTransforms({MakeSet(parent, child, core::kTimeZero, X_PC, true)});
}

}  // namespace framegraph
