#include "call_engine.h"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <span>
#include <thread>

#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

// After a server restart (issue 11, defect 4): what makes a new server answered within a ping of
// the moment it can answer, however long the old one's lease still runs.
//  - The QoS. The request writer is KEEP_LAST (RequestWriterQos in transport/src/topics.cc). A
//    server killed with -9 stays matched, acknowledging nothing, until its lease expires (10 s).
//    Cyclone refuses writes while a writer's unacknowledged data is above its WHC high-water
//    mark; with KEEP_ALL the requests sent into the dead server piled up to that mark (~300
//    lookups) and every later write was refused until the lease ran out, new server or not. A
//    KEEP_LAST history holds at most kRequestHistory samples, so small requests never reach the
//    mark. VOLATILE: a new server is not sent the backlog.
//  - The retry. A timeout clears `confirmed_`; calls then wait as unsent while the executor pings
//    (10 ms each) and the first pong releases them. A ping the new server drops (its reader
//    matched our writer before our writer matched it) costs one ping period, not the writer's
//    heartbeat period (~100 ms), and no real call (a set, say) goes into a server that cannot
//    answer. A pong that arrives after its ping's 10 ms confirms the path all the same.
//  - The server (server_channel.h) answers a new client once it has seen the client's reply
//    reader on the builtin topic: one discovery exchange, milliseconds on loopback.
// tests/integration/service_test.cc, ServiceTest.ANewServerIsAnsweredSoonAfterAKill, measures it.

namespace framegraph::client::internal {
namespace {

using core::ServiceOp;
using core::ServiceResult;

// States of a synchronous call. The caller spins on kWaiting, then announces kSleeping and sleeps
// on a futex; the thread that completes it makes the (costly) wake-up syscall only then.
constexpr std::uint32_t kWaiting = 0;
constexpr std::uint32_t kDone = 1;
constexpr std::uint32_t kSleeping = 2;

/// How long a probe ping waits for its pong before the next one goes out.
constexpr auto kProbePing = std::chrono::milliseconds(10);
/// How often a throttled request write is retried.
constexpr auto kThrottleRetry = std::chrono::microseconds(200);

void FutexWait(std::atomic<std::uint32_t>* word, std::uint32_t expected, CallEngine::Clock::duration timeout) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
  if (ns <= 0) return;
  timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), FUTEX_WAIT_PRIVATE, expected, &ts, nullptr, 0);
}
void FutexWakeAll(std::atomic<std::uint32_t>* word) {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr, nullptr, 0);
}

// Set while a completion runs on the thread that delivered its reply (OnReply): a synchronous call
// made there would wait for a reply that only this very thread can deliver.
thread_local bool t_delivering_reply = false;

core::Error TimeoutError(std::string what) {
  return core::Error{core::ErrorCode::kTimeout, std::move(what), core::ExtrapolationKind::kNone};
}
core::Error ParseError(std::string what) {
  return core::Error{core::ErrorCode::kParse, std::move(what), core::ExtrapolationKind::kNone};
}

std::string Seconds(CallEngine::Clock::duration d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", std::chrono::duration<double>(d).count());
  return buf;
}

bool IsPong(const framegraph_wire_Reply& reply) {
  return reply.results._length == 1 &&
         reply.results._buffer[0]._d == static_cast<std::uint32_t>(transport::ResultShape::kPong);
}

// Said by every "cannot reach a server" message: the causes a user can check, in the order they
// are most often the answer.
constexpr const char* kSecurityCause =
    "if the server runs with DDS Security, this participant may lack a valid identity/permissions for it";

}  // namespace

struct CallEngine::Pending {
  /// Synchronous calls: kWaiting → (kSleeping) → kDone.
  std::atomic<std::uint32_t> state{kWaiting};
  /// Async calls: the completion. Empty for synchronous calls.
  Done done;
  std::uint64_t seq = 0;
  Clock::time_point start;
  Clock::time_point deadline;
  /// What is sent, kept so that each result can be checked against its op.
  std::vector<ServiceOp> ops;
  /// How many ops the caller passed; `refused` holds those refused before sending, by position.
  std::size_t call_size = 0;
  std::vector<std::pair<std::size_t, core::Error>> refused;
  /// Async calls: the deadline timer (written under mutex_ before the request goes out).
  Executor::TimerId timer;
  /// The request has been written (for the timeout message).
  std::atomic<bool> sent{false};
  /// One of the probe's own pings (or a health ping): never re-sent, never clears confirmed_.
  bool probe = false;
  /// Guarded by mutex_ once registered: the replica it was last sent to, when, how often.
  transport::Guid128 target{};
  bool has_target = false;
  std::atomic<std::int64_t> sent_at_ns{0};  // steady clock, for the round trip and failover
  int attempts = 0;
  /// Guarded by mutex_: the places this call holds in replicas' windows (kMaxCallsInFlightPerReplica),
  /// for its request and for a hedged copy. Probe and health pings hold none.
  bool holds_slot = false;
  transport::Guid128 slot{};
  bool holds_hedge_slot = false;
  transport::Guid128 hedge_slot{};
  /// Guarded by mutex_: taken out of pending_ (answered or ended). Its places were given back
  /// then, and none may be taken for it afterwards: a place taken by a thread that had not yet
  /// seen the end would never be given back, and a replica's window would shrink for good.
  bool ended = false;
  /// Every op is safe to repeat (lookups, can_transform, transform_point/pose, convert, frames,
  /// graph, stats, ping, and set: the same set twice is the set once). Stream create/delete are
  /// at-most-once. Slow calls are repeated only when their replica is known to be gone.
  bool repeatable = false;
  /// A wait, or a set (the replica acknowledges a set once the other replicas have it, which may
  /// take up to its replication bound): a late reply is normal, so FailoverDue pings the replica
  /// rather than re-sending at once.
  bool slow = false;
  /// Synchronous calls: the outcome, valid once state is kDone.
  Results results;

  bool async() const { return static_cast<bool>(done); }
};

CallEngine::CallEngine(dds_entity_t participant, Options options) : options_(options) {
  // The matched callback runs on a Cyclone thread: it only posts (no entity is touched there).
  // It can fire before make_unique has returned, so it waits for channel_ (ready_); a match it
  // skips is not lost: the probe reads Connected() itself whenever a call kicks it.
  // The servers callback (a replica came or went) likewise: the executor makes or deletes the
  // replica's request writer (RefreshServers), never the listener.
  channel_ = std::make_unique<transport::ClientChannel>(
      participant, [this](const framegraph_wire_Reply& r, const transport::Guid128& server) { OnReply(r, server); },
      [this] {
        if (ready_.load(std::memory_order_acquire)) executor_.Post([this] { ProbeStep(); });
      },
      [this] {
        if (ready_.load(std::memory_order_acquire)) executor_.Post([this] { RefreshServers(); });
      });
  ready_.store(true, std::memory_order_release);
  executor_.Post([this] { RefreshServers(); });
}

CallEngine::~CallEngine() { Close(); }

void CallEngine::Close() {
  {
    std::lock_guard lock(mutex_);
    if (closing_) return;
    closing_ = true;
    closing_flag_.store(true, std::memory_order_release);
  }
  // 1. The executor runs what is queued (jobs see closing_ and send nothing) and ends; its timers
  //    are dropped (every call they stood for is still in pending_).
  executor_.Stop();
  // 2. No more replies. Deleting the reader waits for a running reply listener; a completion
  //    running there that starts a call sees closing_ and completes it at once.
  channel_.reset();
  // 3. Whatever is left fails, here on the destroying thread (not inside any call).
  std::unordered_map<std::uint64_t, std::shared_ptr<Pending>> left;
  {
    std::lock_guard lock(mutex_);
    left.swap(pending_);
    unsent_.clear();
    throttled_.clear();
    window_waiting_.clear();
  }
  for (auto& [seq, p] : left) {
    Complete(*p, Fail(TimeoutError("client destroyed before the reply arrived"), p->ops.size()));
  }
}

CallEngine::Results CallEngine::Fail(const core::Error& e, std::size_t n) const {
  return Results(std::max<std::size_t>(n, 1), ServiceResult(core::Reply(e)));
}

// ---- calls -----------------------------------------------------------------------------------
std::shared_ptr<CallEngine::Pending> CallEngine::Prepare(std::vector<ServiceOp>& ops, Clock::time_point start,
                                                         Clock::time_point deadline, Results* refused) {
  if (ops.empty()) {
    *refused = Fail(core::InvalidArgument("a call needs at least one op"), 1);
    return nullptr;
  }
  if (ops.size() > transport::kMaxBatchOps) {
    *refused = Fail(core::InvalidArgument("batch of " + std::to_string(ops.size()) + " ops exceeds the limit of " +
                                          std::to_string(transport::kMaxBatchOps)),
                    ops.size());
    return nullptr;
  }
  auto p = std::make_shared<Pending>();
  p->start = start;
  p->deadline = deadline;
  p->call_size = ops.size();
  // What the wire cannot carry (a stamp beyond int32 seconds, a NUL in a name) is refused here,
  // per op and in place, with the error the server's wire mapping would give: a batch answers
  // the rest as it would locally. One check of the whole call first: the usual case costs one pass.
  if (transport::CheckWireLimits(ops).ok()) {
    p->ops = std::move(ops);
  } else {
    for (std::size_t i = 0; i < ops.size(); ++i) {
      core::Status s = transport::CheckWireLimits(std::span<const ServiceOp>(&ops[i], 1));
      if (s.ok()) {
        p->ops.push_back(std::move(ops[i]));
      } else {
        p->refused.emplace_back(i, std::move(s).error());
      }
    }
    if (p->ops.empty()) {
      Results all;
      for (auto& [i, e] : p->refused) all.emplace_back(core::Reply(std::move(e)));
      *refused = std::move(all);
      return nullptr;
    }
  }
  p->repeatable = true;
  for (const ServiceOp& op : p->ops) {
    if (std::holds_alternative<core::WaitOp>(op)) p->slow = true;
    if (const auto* r = std::get_if<core::Request>(&op); r != nullptr && std::holds_alternative<core::SetRequest>(*r)) {
      p->slow = true;
    }
    if (std::holds_alternative<core::CreateStreamOp>(op) || std::holds_alternative<core::DeleteStreamOp>(op)) {
      p->repeatable = false;
    }
  }
  p->seq = next_seq_.fetch_add(1, std::memory_order_relaxed);
  return p;
}

bool CallEngine::Register(const std::shared_ptr<Pending>& p, bool direct, bool* closing) {
  bool kick = false;
  {
    std::lock_guard lock(mutex_);
    if (closing_) {
      *closing = true;
      return false;
    }
    if (direct) direct = p->has_target = PickTargetLocked(nullptr, &p->target);
    pending_.emplace(p->seq, p);
    // Registered first, then timed: a deadline already past finds the call to fail. A call that
    // may be re-sent is timed for its first failover check instead (OnTimer re-arms it).
    if (p->async()) {
      const Clock::time_point when = p->repeatable ? std::min(p->deadline, p->start + FailoverDelay()) : p->deadline;
      p->timer = executor_.Schedule(when, [this, seq = p->seq] { OnTimer(seq); });
    }
    if (!direct) {
      unsent_.push_back(p->seq);
      kick = !probing_;
      probing_ = true;
    }
  }
  if (kick) executor_.Post([this] { ProbeStep(); });
  return direct;
}

CallEngine::SendOutcome CallEngine::TrySend(Pending& p, core::Error* error, bool from_drain) {
  const auto not_sent = [this, &p] {
    std::lock_guard lock(mutex_);
    ReleaseSlotsLocked(p);
  };
  try {
    transport::Guid128 target;
    {
      // The target and a place in its window together, under the lock: one uncontended lock per
      // call, the price of keeping every unanswered request in the writer's history.
      std::lock_guard lock(mutex_);
      if (p.ended) return SendOutcome::kEnded;
      if (!p.has_target) {
        p.has_target = PickTargetLocked(nullptr, &p.target);
        if (!p.has_target) {
          *error = TimeoutError("no framegraph server replica is known to this client");
          return SendOutcome::kFailed;
        }
      }
      if (!p.probe && !AcquireSlotLocked(p, p.target)) {
        QueueForWindowLocked(p, from_drain);
        return SendOutcome::kWindowFull;
      }
      target = p.target;
      if (options_.hedge) TakeHedgePlaceLocked(p);
    }
    transport::WireRequest wire(channel_->id(), p.seq, p.ops);
    p.sent_at_ns.store(Clock::now().time_since_epoch().count(), std::memory_order_relaxed);
    using Outcome = transport::ClientChannel::SendOutcome;
    Outcome outcome = channel_->TrySend(target, wire.get());
    if (outcome == Outcome::kNoSuchServer) {
      // Its writer went with the replica (RefreshServers): once more, to whichever is left.
      {
        std::lock_guard lock(mutex_);
        if (p.ended) return SendOutcome::kEnded;
        p.has_target = PickTargetLocked(&target, &p.target);
        if (p.has_target && !p.probe && !AcquireSlotLocked(p, p.target)) {
          ReleaseSlotsLocked(p);
          QueueForWindowLocked(p, from_drain);
          return SendOutcome::kWindowFull;
        }
        target = p.target;
        if (options_.hedge) TakeHedgePlaceLocked(p);
      }
      if (p.has_target) outcome = channel_->TrySend(target, wire.get());
    }
    if (outcome == Outcome::kSent) {
      p.sent.store(true, std::memory_order_relaxed);
      transport::Guid128 second;
      bool hedge = false;
      if (options_.hedge) {
        std::lock_guard lock(mutex_);
        hedge = p.holds_hedge_slot;  // false once the call has ended: its reply already came
        second = p.hedge_slot;
      }
      if (hedge) Hedge(p, second);
      return SendOutcome::kSent;
    }
    not_sent();
    if (outcome == Outcome::kNoSuchServer) {
      *error = TimeoutError("no framegraph server replica is known to this client");
      return SendOutcome::kFailed;
    }
    throttled_sends_.fetch_add(1, std::memory_order_relaxed);
    return SendOutcome::kThrottled;
  } catch (const std::exception& e) {
    not_sent();
    *error = TimeoutError(std::string("could not send the request: ") + e.what());
    return SendOutcome::kFailed;
  }
}

// ---- the per-replica window ------------------------------------------------------------------
bool CallEngine::TakePlaceLocked(const transport::Guid128& server) {
  int& n = in_flight_[server];
  if (n >= kMaxCallsInFlightPerReplica) return false;
  ++n;
  if (n > max_in_flight_.load(std::memory_order_relaxed)) max_in_flight_.store(n, std::memory_order_relaxed);
  return true;
}

bool CallEngine::AcquireSlotLocked(Pending& p, const transport::Guid128& server) {
  if (p.holds_slot && p.slot == server) return true;
  if (!TakePlaceLocked(server)) return false;
  if (p.holds_slot) ReleaseOneLocked(p.slot);
  p.holds_slot = true;
  p.slot = server;
  return true;
}

int CallEngine::places_held() const {
  std::lock_guard lock(mutex_);
  int n = 0;
  for (const auto& entry : in_flight_) n += entry.second;
  return n;
}

void CallEngine::ReleaseOneLocked(const transport::Guid128& server) {
  if (const auto it = in_flight_.find(server); it != in_flight_.end() && --it->second <= 0) in_flight_.erase(it);
  if (!window_waiting_.empty() && !drain_scheduled_) {
    // Posted, not sent here: this may be Cyclone's receive thread delivering a reply.
    drain_scheduled_ = executor_.Post([this] { DrainWindow(); });
  }
}

void CallEngine::ReleaseSlotsLocked(Pending& p) {
  if (p.holds_slot) {
    p.holds_slot = false;
    ReleaseOneLocked(p.slot);
  }
  if (p.holds_hedge_slot) {
    p.holds_hedge_slot = false;
    ReleaseOneLocked(p.hedge_slot);
  }
}

void CallEngine::QueueForWindowLocked(Pending& p, bool front) {
  p.has_target = false;  // chosen again when it goes out: the preferred replica may have changed
  if (front) {
    // Back from a drain that found the window full again: first in line still, and the drain has
    // stopped, so the next place given back starts another.
    window_waiting_.push_front(p.seq);
    drain_scheduled_ = false;
  } else {
    window_waiting_.push_back(p.seq);
    window_waits_.fetch_add(1, std::memory_order_relaxed);
  }
}

void CallEngine::DrainWindow() {
  for (;;) {
    std::shared_ptr<Pending> p;
    transport::Guid128 to;
    bool resend = false;
    {
      std::lock_guard lock(mutex_);
      while (!window_waiting_.empty() && !pending_.contains(window_waiting_.front())) window_waiting_.pop_front();
      if (closing_ || window_waiting_.empty()) {
        drain_scheduled_ = false;
        return;
      }
      p = pending_.at(window_waiting_.front());
      window_waiting_.pop_front();
      // A call moved by a failover whose new replica's window was full goes out as a re-send (a
      // wait with what is left of its timeout); one never sent, as a first send.
      if (Clock::now() >= p->deadline) continue;  // its deadline timer (or caller) ends it
      resend = p->sent.load(std::memory_order_relaxed);
      if (resend && !PickTargetLocked(nullptr, &to)) continue;  // no replica at all: its deadline ends it
    }
    const bool full = resend ? !Resend(p, to, true) : SendOrRetry(p, true) == SendOutcome::kWindowFull;
    if (full) return;  // back at the front of the line; the next place given back drains again
  }
}

void CallEngine::TakeHedgePlaceLocked(Pending& p) {
  if (p.holds_hedge_slot) {  // from an earlier target (TrySend picked again): chosen afresh
    p.holds_hedge_slot = false;
    ReleaseOneLocked(p.hedge_slot);
  }
  // Quick idempotent calls only: a set waits for the other replicas and a wait for its transform,
  // so for them a second copy buys nothing; probes are addressed to one replica on purpose.
  if (p.ended || p.probe || !p.repeatable || p.slow || p.attempts > 0) return;
  for (const transport::Guid128& s : servers_) {
    if (s != p.target && channel_->Connected(s)) {
      // A full window there: no second copy (the call still has its first).
      if (!TakePlaceLocked(s)) return;
      p.holds_hedge_slot = true;
      p.hedge_slot = s;
      return;
    }
  }
}

void CallEngine::Hedge(Pending& p, const transport::Guid128& second) {
  bool sent = false;
  try {
    transport::WireRequest wire(channel_->id(), p.seq, p.ops);
    sent = channel_->TrySend(second, wire.get()) == transport::ClientChannel::SendOutcome::kSent;
    if (sent) hedged_.fetch_add(1, std::memory_order_relaxed);
    // Throttled or gone: the call still has its first copy (and its failover check).
  } catch (const std::exception& e) {
    transport::Logger()->warn("hedging request {}: {}", p.seq, e.what());
  }
  if (!sent) {
    std::lock_guard lock(mutex_);
    if (p.holds_hedge_slot && p.hedge_slot == second) {
      p.holds_hedge_slot = false;
      ReleaseOneLocked(p.hedge_slot);
    }
  }
}

CallEngine::SendOutcome CallEngine::SendOrRetry(const std::shared_ptr<Pending>& p, bool from_drain) {
  {
    // Behind calls already waiting for the writer: in order, and without a write that would be
    // refused too.
    std::lock_guard lock(mutex_);
    if (!throttled_.empty()) {
      throttled_.push_back(p->seq);
      return SendOutcome::kThrottled;
    }
  }
  core::Error error;
  const SendOutcome outcome = TrySend(*p, &error, from_drain);
  switch (outcome) {
    case SendOutcome::kSent:
    case SendOutcome::kWindowFull:  // queued for the window
    case SendOutcome::kEnded:
      break;
    case SendOutcome::kThrottled:
      QueueThrottled(p->seq);
      break;
    case SendOutcome::kFailed:
      FailUnsendable(p->seq, error);
      break;
  }
  return outcome;
}

void CallEngine::QueueThrottled(std::uint64_t seq) {
  // Cyclone ends the throttling once the server acknowledges, which it learns on its receive
  // thread, so this must not wait here (it may be that thread: a completion's next call). The
  // executor retries the oldest throttled call every kThrottleRetry, and the rest after it: one
  // write attempt per period however many calls wait (a retry timer per call made a burst of a
  // thousand throttled calls a thousand writes every 200 µs). A call's deadline timer ends it.
  bool schedule;
  {
    std::lock_guard lock(mutex_);
    throttled_.push_back(seq);
    schedule = !retry_scheduled_;
    retry_scheduled_ = true;
  }
  if (schedule) executor_.Schedule(Clock::now() + kThrottleRetry, [this] { RetryThrottled(); });
}

void CallEngine::RetryThrottled() {
  for (;;) {
    std::shared_ptr<Pending> p;
    {
      std::lock_guard lock(mutex_);
      while (!throttled_.empty() && !pending_.contains(throttled_.front())) throttled_.pop_front();
      if (closing_ || throttled_.empty()) {
        retry_scheduled_ = false;
        return;
      }
      p = pending_.at(throttled_.front());
    }
    core::Error error;
    const SendOutcome outcome = TrySend(*p, &error);
    if (outcome == SendOutcome::kThrottled) {
      executor_.Schedule(Clock::now() + kThrottleRetry, [this] { RetryThrottled(); });
      return;
    }
    {
      std::lock_guard lock(mutex_);
      if (!throttled_.empty() && throttled_.front() == p->seq) throttled_.pop_front();
    }
    if (outcome == SendOutcome::kFailed) FailUnsendable(p->seq, error);
  }
}

void CallEngine::FailUnsendable(std::uint64_t seq, const core::Error& error) {
  std::shared_ptr<Pending> taken = Take(seq);
  if (taken == nullptr) return;  // its deadline came first
  Results results = Fail(error, taken->ops.size());
  if (executor_.OnExecutorThread()) {
    Complete(*taken, std::move(results));
  } else if (!executor_.Post([this, taken, results]() mutable { Complete(*taken, std::move(results)); })) {
    Complete(*taken, std::move(results));  // closing: the executor has ended
  }
}

std::shared_ptr<CallEngine::Pending> CallEngine::Take(std::uint64_t seq) {
  std::lock_guard lock(mutex_);
  const auto it = pending_.find(seq);
  if (it == pending_.end()) return nullptr;
  std::shared_ptr<Pending> p = std::move(it->second);
  pending_.erase(it);
  p->ended = true;
  ReleaseSlotsLocked(*p);  // answered or ended: its places in the windows go to waiting calls
  return p;
}

void CallEngine::Complete(Pending& p, Results results) {
  if (!p.refused.empty()) {
    // Put the refused ops' errors back in their places among the server's results.
    Results merged;
    merged.reserve(p.call_size);
    std::size_t next = 0;
    auto refused = p.refused.begin();
    for (std::size_t i = 0; i < p.call_size; ++i) {
      if (refused != p.refused.end() && refused->first == i) {
        merged.emplace_back(core::Reply(refused->second));
        ++refused;
      } else {
        merged.push_back(next < results.size() ? std::move(results[next]) : ServiceResult{});
        ++next;
      }
    }
    results = std::move(merged);
  }
  if (p.async()) {
    p.done(std::move(results));
    return;
  }
  p.results = std::move(results);
  if (p.state.exchange(kDone, std::memory_order_acq_rel) == kSleeping) FutexWakeAll(&p.state);
}

// ---- replicas and failover -------------------------------------------------------------------
// The policy (docs/service.md, "Replicas"): a call goes to the preferred replica, which is the
// first to answer a probe ping and then sticks. A sent call not answered within FailoverDelay()
// makes its replica a suspect (avoided until it is seen alive again or kSuspectFor has passed): every call in flight to it that is safe
// to repeat is re-sent, with the same sequence number, to another connected replica, which becomes
// the preferred one. The first reply wins; the other, if it ever comes, is counted as late. A call
// with a wait in it is not re-sent on a timer (a wait legitimately takes long): its replica gets a
// health ping instead, and only a ping that goes unanswered moves the wait, with its remaining
// timeout. With a single replica nothing is ever re-sent: a slow server is not sent more work.
namespace {
/// How long a replica that missed a failover deadline is avoided when another is available, unless
/// a reply from it shows it alive first (OnReply): a participant's lease (Cyclone's default, 10 s),
/// after which a replica that died has left discovery and servers_ anyway. Shorter (it was 2 s), a
/// replica killed -9 but still matched became a choice again before its lease ended, and a second
/// kill could send calls into it: two failover hops instead of one. A restarted replica is a new
/// participant, never a suspect.
constexpr auto kSuspectFor = std::chrono::seconds(10);
/// Failover waits at least this many recent round trips (a loaded replica is slow, not dead).
constexpr int kFailoverRoundTrips = 8;
}  // namespace

transport::Guid128 CallEngine::preferred_server() const {
  std::lock_guard lock(mutex_);
  return have_preferred_ ? preferred_ : transport::Guid128{};
}

std::vector<transport::Guid128> CallEngine::connected_servers() const {
  std::vector<transport::Guid128> out;
  std::lock_guard lock(mutex_);
  for (const transport::Guid128& s : servers_) {
    if (channel_->Connected(s)) out.push_back(s);
  }
  return out;
}

void CallEngine::RefreshServers() {
  if (closing_flag_.load(std::memory_order_acquire)) return;
  std::vector<transport::Guid128> servers = channel_->SyncServers();
  {
    std::lock_guard lock(mutex_);
    servers_ = std::move(servers);
    const auto known = [this](const transport::Guid128& s) {
      return std::find(servers_.begin(), servers_.end(), s) != servers_.end();
    };
    if (have_preferred_ && !known(preferred_)) have_preferred_ = false;
    std::erase_if(suspects_, [&](const auto& entry) { return !known(entry.first); });
  }
  ProbeStep();
}

bool CallEngine::PickTargetLocked(const transport::Guid128* avoid, transport::Guid128* target) {
  const auto avoided = [avoid](const transport::Guid128& s) { return avoid != nullptr && s == *avoid; };
  if (have_preferred_ && !avoided(preferred_)) {
    *target = preferred_;
    return true;
  }
  const Clock::time_point now = Clock::now();
  std::erase_if(suspects_, [now](const auto& entry) { return entry.second <= now; });
  const auto suspect = [this](const transport::Guid128& s) {
    return std::any_of(suspects_.begin(), suspects_.end(), [&](const auto& entry) { return entry.first == s; });
  };
  const transport::Guid128* fallback = nullptr;
  for (const transport::Guid128& s : servers_) {
    if (avoided(s) || !channel_->Connected(s)) continue;
    if (!suspect(s)) {
      *target = s;
      return true;
    }
    if (fallback == nullptr) fallback = &s;
  }
  if (fallback != nullptr) {
    *target = *fallback;
    return true;
  }
  if (avoid != nullptr && std::find(servers_.begin(), servers_.end(), *avoid) != servers_.end()) {
    *target = *avoid;
    return true;
  }
  if (!servers_.empty()) {
    *target = servers_.front();
    return true;
  }
  return false;
}

CallEngine::Clock::duration CallEngine::FailoverDelay() const {
  const auto recent = std::chrono::nanoseconds(kFailoverRoundTrips * reply_rtt_ewma_ns_.load(std::memory_order_relaxed));
  return std::max<Clock::duration>(options_.failover_delay, recent);
}

void CallEngine::FailoverDue(const std::shared_ptr<Pending>& p) {
  if (p->probe || !p->repeatable || !p->sent.load(std::memory_order_relaxed)) return;
  transport::Guid128 from;
  {
    std::lock_guard lock(mutex_);
    if (!pending_.contains(p->seq) || !p->has_target) return;
    from = p->target;
  }
  if (p->slow) {
    HealthPing(from);
    return;
  }
  SuspectServer(from);
}

void CallEngine::SuspectServer(const transport::Guid128& server) {
  std::vector<std::shared_ptr<Pending>> moved;
  transport::Guid128 to;
  {
    std::lock_guard lock(mutex_);
    if (closing_ || !PickTargetLocked(&server, &to) || to == server) return;  // nowhere else to go
    const Clock::time_point until = Clock::now() + kSuspectFor;
    bool listed = false;
    for (auto& entry : suspects_) {
      if (entry.first == server) {
        entry.second = until;
        listed = true;
      }
    }
    if (!listed) suspects_.emplace_back(server, until);
    have_suspects_.store(true, std::memory_order_release);
    if (!have_preferred_ || preferred_ == server) {
      preferred_ = to;
      have_preferred_ = true;
    }
    for (const auto& [seq, q] : pending_) {
      if (!q->probe && q->repeatable && q->has_target && q->target == server && q->sent.load(std::memory_order_relaxed)) {
        moved.push_back(q);
      }
    }
  }
  for (const auto& q : moved) Resend(q, to);
}

bool CallEngine::Resend(const std::shared_ptr<Pending>& p, const transport::Guid128& to, bool from_drain) {
  std::vector<ServiceOp> ops;
  {
    std::lock_guard lock(mutex_);
    if (p->ended) return true;
    if (!AcquireSlotLocked(*p, to)) {
      // The new replica's window is full: the call waits for a place there, and gives back the
      // one it held at the replica it leaves.
      ReleaseSlotsLocked(*p);
      QueueForWindowLocked(*p, from_drain);
      return false;
    }
    p->target = to;
    p->has_target = true;
    ++p->attempts;
    ops = p->ops;  // a copy: several threads may re-send one call
  }
  const Clock::time_point now = Clock::now();
  for (ServiceOp& op : ops) {
    // A wait continues with what is left of its own timeout (never a fresh one).
    if (auto* wait = std::get_if<core::WaitOp>(&op)) {
      const auto left = wait->timeout - std::chrono::duration_cast<core::Duration>(now - p->start);
      wait->timeout = std::max(core::Duration::zero(), left);
    }
  }
  try {
    transport::WireRequest wire(channel_->id(), p->seq, ops);
    p->sent_at_ns.store(now.time_since_epoch().count(), std::memory_order_relaxed);
    if (channel_->TrySend(to, wire.get()) == transport::ClientChannel::SendOutcome::kSent) {
      failovers_.fetch_add(1, std::memory_order_relaxed);
    }
    // Throttled or gone: the next failover check tries again, the deadline ends it.
  } catch (const std::exception& e) {
    transport::Logger()->warn("re-sending request {}: {}", p->seq, e.what());
  }
  return true;
}

void CallEngine::OnTimer(std::uint64_t seq) {
  std::shared_ptr<Pending> p;
  {
    std::lock_guard lock(mutex_);
    const auto it = pending_.find(seq);
    if (it == pending_.end()) return;
    p = it->second;
  }
  const Clock::time_point now = Clock::now();
  if (now >= p->deadline) {
    Expire(seq);
    return;
  }
  FailoverDue(p);
  std::lock_guard lock(mutex_);
  if (closing_ || !pending_.contains(seq)) return;
  p->timer = executor_.Schedule(std::min(p->deadline, now + FailoverDelay()), [this, seq] { OnTimer(seq); });
}

void CallEngine::HealthPing(const transport::Guid128& server) {
  auto ping = std::make_shared<Pending>();
  {
    std::lock_guard lock(mutex_);
    if (closing_ || std::find(health_pings_.begin(), health_pings_.end(), server) != health_pings_.end()) return;
    health_pings_.push_back(server);
    ping->probe = true;
    ping->ops.emplace_back(core::PingOp{});
    ping->call_size = 1;
    ping->start = Clock::now();
    ping->deadline = ping->start + FailoverDelay();
    ping->seq = next_seq_.fetch_add(1, std::memory_order_relaxed);
    ping->target = server;
    ping->has_target = true;
    ping->done = [this, server](Results results) {
      const bool pong = results.size() == 1 && std::holds_alternative<core::PongResult>(results.front());
      {
        std::lock_guard inner(mutex_);
        std::erase(health_pings_, server);
      }
      // Unanswered: the waits (and anything else) in flight there move on, from the executor.
      if (!pong) executor_.Post([this, server] { SuspectServer(server); });
    };
    pending_.emplace(ping->seq, ping);
    ping->timer = executor_.Schedule(ping->deadline, [this, seq = ping->seq] { Expire(seq); });
  }
  SendOrRetry(ping);
}

void CallEngine::Expire(std::uint64_t seq) {
  std::shared_ptr<Pending> p = Take(seq);
  if (p == nullptr) return;
  // A probe ping's timeout says nothing new (the path is unconfirmed already), and a late pong
  // may have confirmed it meanwhile.
  if (!p->probe) confirmed_.store(false, std::memory_order_release);
  Complete(*p, Fail(TimeoutError(TimeoutMessage(*p, Clock::now())), p->ops.size()));
}

std::string CallEngine::TimeoutMessage(const Pending& p, Clock::time_point now) const {
  const std::string domain = std::to_string(options_.domain_id);
  const std::string waited = Seconds(now - p.start);
  if (p.sent.load(std::memory_order_relaxed)) {
    return "no reply from framegraphd within " + waited + " s (request " + std::to_string(p.seq) +
           " on DDS domain " + domain + "; the server may be down, restarting or overloaded)";
  }
  if (channel_ == nullptr || !channel_->Connected()) {
    return "no framegraph server found on DDS domain " + domain + " within " + waited +
           " s (no server's request reader matched this client). Likely causes: framegraphd is not running or "
           "still starting; it runs on another domain (--domain); the Cyclone DDS configuration "
           "(CYCLONEDDS_URI or --cyclone-config) does not reach it (network interface, peers, multicast); " +
           std::string(kSecurityCause);
  }
  return "a framegraph server matched on DDS domain " + domain + " but answered no ping within " + waited +
         " s. Likely causes: it is starting, overloaded or stopped; it was killed and its match has not expired "
         "yet (its lease, 10 s by default); its replies cannot reach this participant (network configuration); " +
         std::string(kSecurityCause);
}

CallEngine::Results CallEngine::Call(std::vector<ServiceOp> ops, Clock::duration timeout) {
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + timeout;
  if (t_delivering_reply || executor_.OnExecutorThread()) {
    return Fail(core::InvalidArgument("a synchronous call from a completion callback would wait for the thread "
                                      "that has to deliver its reply: use CallAsync there"),
                ops.size());
  }
  if (closing_flag_.load(std::memory_order_acquire)) {
    return Fail(TimeoutError("client destroyed before the call was sent"), ops.size());
  }
  Results refused;
  std::shared_ptr<Pending> p = Prepare(ops, start, deadline, &refused);
  if (p == nullptr) return refused;
  const bool direct = confirmed_.load(std::memory_order_acquire) && channel_->Connected();
  bool closing = false;
  if (!Register(p, direct, &closing) && closing) {
    return Fail(TimeoutError("client destroyed before the call was sent"), p->call_size);
  }
  if (direct) {
    core::Error error;
    SendOutcome outcome = TrySend(*p, &error);
    // Throttled on the caller's own thread (never Cyclone's: see the check above), so it may wait.
    while (outcome == SendOutcome::kThrottled && Clock::now() < deadline) {
      std::this_thread::sleep_for(kThrottleRetry);
      outcome = TrySend(*p, &error);
    }
    // kWindowFull: it waits for the window (DrainWindow sends it); the caller waits as for a reply.
    if (outcome != SendOutcome::kSent && outcome != SendOutcome::kWindowFull) {
      if (outcome == SendOutcome::kThrottled) {
        error = TimeoutError("the request writer stayed throttled (server not acknowledging) until the deadline");
      }
      if (Take(p->seq) != nullptr) {
        Complete(*p, Fail(error, p->ops.size()));
        return std::move(p->results);
      }
      // Completed meanwhile (Close): fall through to collect it.
    }
  }
  return WaitSync(p, direct);
}

CallEngine::Results CallEngine::WaitSync(const std::shared_ptr<Pending>& p, bool direct) {
  // Spin briefly: the reply usually arrives within one DDS round trip. Only while recent round
  // trips have fit in the spin budget, though: under load (many clients queued on the server)
  // replies take milliseconds, and a spinning caller then only steals the core that the server
  // and Cyclone's receive threads need (16 client processes on 2 cores: 2.2x the throughput
  // without the spin). A call waiting for the probe does not spin: its reply is several hops off.
  const auto spin_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(options_.spin).count();
  const auto rtt_ns = rtt_ewma_ns_.load(std::memory_order_relaxed);
  if (direct && rtt_ns < spin_ns) {
    const Clock::time_point spin_until = std::min(p->deadline, Clock::now() + options_.spin);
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
    // Asleep until the reply, the deadline or the next failover check, whichever comes first.
    // The failover runs here, on the caller's own thread: nothing is added to the reply path.
    Clock::time_point failover_at = p->start + FailoverDelay();
    for (;;) {
      const auto now = Clock::now();
      if (p->state.load(std::memory_order_acquire) == kDone || now >= p->deadline) break;
      if (now >= failover_at) {
        FailoverDue(p);
        failover_at = now + FailoverDelay();
        continue;
      }
      FutexWait(&p->state, kSleeping, std::min(p->deadline, failover_at) - now);
    }
  }
  if (p->state.load(std::memory_order_acquire) != kDone) {
    if (Take(p->seq) != nullptr) {
      confirmed_.store(false, std::memory_order_release);
      Complete(*p, Fail(TimeoutError(TimeoutMessage(*p, Clock::now())), p->ops.size()));
      return std::move(p->results);
    }
    // Taken by the thread delivering the reply right now: wait for it to land.
    while (p->state.load(std::memory_order_acquire) != kDone) std::this_thread::yield();
  }
  if (direct) {
    // Round-trip EWMA (weight 1/8) for the spin decision; racy updates from concurrent calls are
    // fine. Each sample is capped at twice the spin budget, so one stall (a page fault, a
    // descheduled server) does not switch spinning off for the next dozen calls.
    const auto rtt = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - p->start).count();
    const auto sample = std::min<std::int64_t>(rtt, 2 * spin_ns);
    rtt_ewma_ns_.store(rtt_ns + (sample - rtt_ns) / 8, std::memory_order_relaxed);
  }
  return std::move(p->results);
}

void CallEngine::CallAsync(std::vector<ServiceOp> ops, Clock::duration timeout, Done done) {
  const Clock::time_point start = Clock::now();
  if (closing_flag_.load(std::memory_order_acquire)) {
    // Started from a completion while the client is being destroyed: the executor may be gone
    // and the channel with it, so this one completes at once (the one documented exception).
    done(Fail(TimeoutError("client destroyed before the call was sent"), ops.size()));
    return;
  }
  Results refused;
  std::shared_ptr<Pending> p = Prepare(ops, start, start + timeout, &refused);
  if (p == nullptr) {
    // Refused before sending: completed on the executor, never inside this call (a caller that
    // holds a lock its completion takes would deadlock, a retrying chain would recurse).
    auto job = [done = std::move(done), refused = std::move(refused)]() mutable { done(std::move(refused)); };
    if (!executor_.Post(job)) job();
    return;
  }
  p->done = std::move(done);
  const bool direct = confirmed_.load(std::memory_order_acquire) && channel_->Connected();
  bool closing = false;
  if (Register(p, direct, &closing)) {
    SendOrRetry(p);
  } else if (closing) {
    p->done(Fail(TimeoutError("client destroyed before the call was sent"), p->call_size));
  }
}

// ---- replies ---------------------------------------------------------------------------------
CallEngine::Results CallEngine::Checked(const Pending& p, const framegraph_wire_Reply& reply) {
  const std::size_t n = p.ops.size();
  const std::size_t k = reply.results._length;
  Results results;
  results.reserve(n);
  if (k == n) {
    for (std::size_t i = 0; i < n; ++i) {
      ServiceResult r = transport::FromWire(reply.results._buffer[i]);
      if (!core::Answers(p.ops[i], r)) {
        mismatched_.fetch_add(1, std::memory_order_relaxed);
        r = core::Reply(ParseError("the reply to op " + std::to_string(i) + " (" + std::string(core::OpName(p.ops[i])) +
                                   ") does not answer it: it holds a result of shape " +
                                   std::to_string(static_cast<std::uint32_t>(transport::ShapeOf(r)))));
      }
      results.push_back(std::move(r));
    }
    return results;
  }
  if (k == 1) {
    // One error for the whole request (the server's answer to a request it refuses as a whole):
    // every op gets it.
    ServiceResult r = transport::FromWire(reply.results._buffer[0]);
    if (const core::Error* e = core::ErrorOf(r)) return Results(n, ServiceResult(core::Reply(*e)));
  }
  mismatched_.fetch_add(1, std::memory_order_relaxed);
  return Results(n, ServiceResult(core::Reply(ParseError("the reply holds " + std::to_string(k) + " results for " +
                                                         std::to_string(n) + " ops"))));
}

void CallEngine::OnReply(const framegraph_wire_Reply& reply, const transport::Guid128& server) {
  confirmed_.store(true, std::memory_order_release);
  if (have_suspects_.load(std::memory_order_acquire) && server != transport::Guid128{}) {
    // A reply, even a late one, shows its replica alive: it is no longer avoided.
    std::lock_guard lock(mutex_);
    std::erase_if(suspects_, [&](const auto& entry) { return entry.first == server; });
    have_suspects_.store(!suspects_.empty(), std::memory_order_release);
  }
  std::shared_ptr<Pending> p = Take(reply.seq);
  if (p == nullptr) {
    // A probe ping's pong after its 10 ms is expected; anything else answered a call that had
    // already ended (or was answered by the other replica first, after a failover).
    if (IsPong(reply)) {
      OnLatePong(server);
    } else {
      late_.fetch_add(1, std::memory_order_relaxed);
    }
    return;
  }
  if (p->async()) executor_.Cancel(p->timer);
  // The round trip of the latest send, for FailoverDelay (EWMA, weight 1/8).
  const std::int64_t rtt = Clock::now().time_since_epoch().count() - p->sent_at_ns.load(std::memory_order_relaxed);
  const std::int64_t old = reply_rtt_ewma_ns_.load(std::memory_order_relaxed);
  reply_rtt_ewma_ns_.store(old + (rtt - old) / 8, std::memory_order_relaxed);
  if (p->attempts > 0 && server != transport::Guid128{}) {
    // A re-sent call was answered: calls stick with the replica that answered it.
    std::lock_guard lock(mutex_);
    preferred_ = server;
    have_preferred_ = true;
  }
  Results results = Checked(*p, reply);
  struct Delivering {  // reset even if the completion throws
    Delivering() { t_delivering_reply = true; }
    ~Delivering() { t_delivering_reply = false; }
  } delivering;
  Complete(*p, std::move(results));
}

// ---- the probe -------------------------------------------------------------------------------
void CallEngine::ProbeStep() {
  const bool connected = channel_->Connected();
  std::vector<std::shared_ptr<Pending>> pings;
  {
    std::lock_guard lock(mutex_);
    // Calls that ended while unsent (their deadline, or a synchronous caller that gave up) leave
    // their number behind.
    std::erase_if(unsent_, [this](std::uint64_t seq) { return !pending_.contains(seq); });
    if (closing_ || unsent_.empty()) {
      probing_ = false;
      return;
    }
    probing_ = true;
    if (!(confirmed_.load(std::memory_order_acquire) && connected && have_preferred_)) {
      // Not matched: the channel's matched callback calls again. Pings out: their ends do.
      if (!connected || pings_in_flight_ > 0) return;
      // One ping to each connected replica: the first to answer becomes the preferred one.
      for (const transport::Guid128& server : servers_) {
        if (!channel_->Connected(server)) continue;
        auto ping = std::make_shared<Pending>();
        ping->probe = true;
        ping->ops.emplace_back(core::PingOp{});
        ping->call_size = 1;
        ping->start = Clock::now();
        ping->deadline = ping->start + kProbePing;
        ping->seq = next_seq_.fetch_add(1, std::memory_order_relaxed);
        ping->target = server;
        ping->has_target = true;
        ping->done = [this, server](Results results) { OnProbeDone(results, server); };
        pending_.emplace(ping->seq, ping);
        ping->timer = executor_.Schedule(ping->deadline, [this, seq = ping->seq] { Expire(seq); });
        ++pings_in_flight_;
        pings.push_back(std::move(ping));
      }
      if (pings.empty()) return;
    }
  }
  if (!pings.empty()) {
    for (const auto& ping : pings) SendOrRetry(ping);
  } else {
    FlushUnsent();
  }
}

void CallEngine::OnProbeDone(const Results& results, const transport::Guid128& server) {
  const bool pong = results.size() == 1 && std::holds_alternative<core::PongResult>(results.front());
  {
    std::lock_guard lock(mutex_);
    --pings_in_flight_;
    if (pong) PreferIfNoneLocked(server);
  }
  if (pong) confirmed_.store(true, std::memory_order_release);
  executor_.Post([this] { ProbeStep(); });  // fails only while closing, when nothing waits
}

// A pong later than kProbePing means a round trip longer than that (a real network: issue 13's
// delayed links, 80 ms host to host), not a dead path. The replica that answered becomes the
// preferred one, as a pong in time would have made it; without this, a client whose round trip
// exceeds kProbePing pings until its calls time out ("answered no ping"), every pong too late.
void CallEngine::OnLatePong(const transport::Guid128& server) {
  {
    std::lock_guard lock(mutex_);
    const bool known = std::find(servers_.begin(), servers_.end(), server) != servers_.end();
    if (closing_ || !known || !PreferIfNoneLocked(server)) return;
  }
  executor_.Post([this] { ProbeStep(); });  // the unsent calls go now; fails only while closing
}

bool CallEngine::PreferIfNoneLocked(const transport::Guid128& server) {
  if (have_preferred_ && std::find(servers_.begin(), servers_.end(), preferred_) != servers_.end()) return false;
  preferred_ = server;
  have_preferred_ = true;
  return true;
}

void CallEngine::FlushUnsent() {
  std::vector<std::shared_ptr<Pending>> ready;
  {
    std::lock_guard lock(mutex_);
    for (std::uint64_t seq : unsent_) {
      if (const auto it = pending_.find(seq); it != pending_.end()) ready.push_back(it->second);
    }
    unsent_.clear();
    probing_ = false;
  }
  // In call order. A synchronous caller keeps waiting on its own deadline; this thread only sends.
  for (const auto& p : ready) SendOrRetry(p);
}

}  // namespace framegraph::client::internal
