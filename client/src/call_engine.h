#pragma once

// The client's call engine (client-internal, not installed): pending calls, their deadlines, the
// probe that waits for a server, and the delivery of replies.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <dds/dds.h>

#include "executor.h"
#include "framegraph.h"
#include "framegraph/core/result.h"
#include "framegraph/core/service.h"
#include "framegraph/transport/client_channel.h"
#include "framegraph/transport/topics.h"

namespace framegraph::client::internal {

/// How many calls may be in flight to one replica at once (the window, issue 11): the request
/// writer's history depth, less the places kept for the engine's own pings (at most one probe ping
/// and one health ping per replica at a time, which do not wait for the window: they are what finds
/// out whether the replica answers). So every request a replica has not answered is still in its
/// writer's history, and Cyclone can retransmit it after a lost packet.
inline constexpr int kPingsPerReplica = 2;
inline constexpr int kMaxCallsInFlightPerReplica = transport::kRequestHistory - kPingsPerReplica;

/// Sends calls (a vector of ops each) to framegraphd and hands back one result per op.
///
/// How a call travels:
///  - **Direct** (the usual case: a server has answered since the last timeout). The call is
///    registered under its sequence number and written at once on the caller's thread. A
///    synchronous caller spins briefly, then sleeps on a futex; an async call's deadline is a
///    timer on the executor. The reply is delivered on Cyclone's receive thread: it wakes the
///    synchronous caller, or runs the async completion right there, and that completion may start
///    the next call. No thread hand-off on this path.
///  - **Waiting for the window.** At most kMaxCallsInFlightPerReplica calls are in flight (sent and
///    unanswered) to one replica at once: the request writer keeps only the last kRequestHistory
///    requests (KEEP_LAST, transport/topics.h), so a request beyond that many could drop out of the
///    history before it is acknowledged, and a lost packet would then lose it for good. A call that
///    finds its replica's window full waits, in call order, and goes out (to whichever replica is
///    preferred then) as replies free the window; its deadline applies while it waits.
///  - **Waiting for a server** (fresh client, or after a timeout). The call is registered as
///    unsent. The executor probes with side-effect-free pings (10 ms each) once the request
///    writer has matched a server (the channel's matched callback kicks it, no polling); the first
///    pong confirms the path and the executor sends every unsent call. Probing keeps real calls
///    off a path that cannot answer (a set must not vanish into a dead server) and finds a new
///    server within a ping after it can answer (see the restart note in call_engine.cc).
///
/// Who completes a call: exactly the one that removes it from the pending table (its reply, its
/// deadline timer, a failed send, or Close), so a call completes exactly once. A completion never
/// runs inside the call that started it (failures before sending complete on the executor), except
/// for a call started while the engine closes, which completes at once with "client destroyed".
///
/// Every result is checked against its op (core::Answers) and the count against the ops: a reply
/// that does not answer its call becomes kParse errors that say why, never a wrong-typed answer.
///
/// Thread-safety: Call, CallAsync and the accessors may be called from any thread; Call not from a
/// completion (it refuses: its reply would need the thread it blocks). Close from the owner only.
/// Non-copyable, non-movable (Cyclone and the executor hold `this`).
class CallEngine {
 public:
  using Clock = std::chrono::steady_clock;
  using Results = std::vector<core::ServiceResult>;
  using Done = std::function<void(Results)>;

  struct Options {
    int domain_id = 0;
    /// Spin budget of synchronous callers (ClientOptions::spin).
    std::chrono::microseconds spin{100};
    /// ClientOptions::failover_delay.
    std::chrono::milliseconds failover_delay{100};
    /// ClientOptions::hedge.
    bool hedge = false;
  };

  CallEngine(dds_entity_t participant, Options options);
  /// Close().
  ~CallEngine();
  CallEngine(const CallEngine&) = delete;
  CallEngine& operator=(const CallEngine&) = delete;

  /// Fails whatever is pending with kTimeout "client destroyed", ends the executor, deletes the
  /// channel. Idempotent. Not from a completion of this engine.
  void Close();

  Results Call(std::vector<core::ServiceOp> ops, Clock::duration timeout);
  void CallAsync(std::vector<core::ServiceOp> ops, Clock::duration timeout, Done done);

  transport::Guid128 id() const { return channel_->id(); }
  std::uint64_t foreign_replies() const { return channel_->foreign_replies(); }
  std::uint64_t late_replies() const { return late_.load(std::memory_order_relaxed); }
  std::uint64_t throttled_sends() const { return throttled_sends_.load(std::memory_order_relaxed); }
  /// Replies refused because they did not answer their call (wrong count or result type).
  std::uint64_t mismatched_replies() const { return mismatched_.load(std::memory_order_relaxed); }
  /// Requests re-sent to another replica because theirs did not answer in time.
  std::uint64_t failovers() const { return failovers_.load(std::memory_order_relaxed); }
  /// Requests also sent to a second replica (Options::hedge).
  std::uint64_t hedged() const { return hedged_.load(std::memory_order_relaxed); }
  /// Calls that found their replica's window full and waited for a place (issue 11).
  std::uint64_t window_waits() const { return window_waits_.load(std::memory_order_relaxed); }
  /// The most calls in flight to one replica at once so far (at most kMaxCallsInFlightPerReplica).
  int max_in_flight() const { return max_in_flight_.load(std::memory_order_relaxed); }
  /// Places held now in all replicas' windows: one per request written and not yet answered or
  /// ended, a hedged copy counted on its own. 0 whenever no call is in flight.
  int places_held() const;
  /// The replica calls go to now ({0,0}: none chosen yet).
  transport::Guid128 preferred_server() const;
  /// The replicas known (discovered) now whose request reader has matched this client's writer.
  std::vector<transport::Guid128> connected_servers() const;

 private:
  struct Pending;
  /// kWindowFull: not sent, and queued for the window (DrainWindow sends it). kEnded: not sent,
  /// because the call had already ended (its deadline, or Close) and holds no place any more.
  enum class SendOutcome { kSent, kThrottled, kFailed, kWindowFull, kEnded };
  /// Under mutex_, before `p`'s first copy is written (Options::hedge): a place in the window of
  /// one other connected replica, for the second copy. Taken before the first write, so the reply
  /// to that write, which may come before the writer has returned, finds it and gives it back.
  void TakeHedgePlaceLocked(Pending& p);
  /// Options::hedge: `p`, just sent to its target, goes to `second` too (its place taken above).
  void Hedge(Pending& p, const transport::Guid128& second);

  /// The pending call for `ops`, or the results that answer it at once (refused before sending).
  std::shared_ptr<Pending> Prepare(std::vector<core::ServiceOp>& ops, Clock::time_point start,
                                   Clock::time_point deadline, Results* refused);
  /// Registers `p` (and an async call's deadline timer); unless `direct`, queues it as unsent and
  /// kicks the probe. Returns `direct`; false, with *closing set and nothing registered, when the
  /// engine is closing.
  bool Register(const std::shared_ptr<Pending>& p, bool direct, bool* closing);
  /// One non-blocking write of p's request to p.target (another replica if that one has gone).
  /// kFailed fills *error. kWindowFull when the target's window is full: then p waits in
  /// window_waiting_ (at its front when `from_drain`, keeping the call order), and goes out later.
  SendOutcome TrySend(Pending& p, core::Error* error, bool from_drain = false);
  // ---- the per-replica window (under mutex_) ----
  /// Takes a place for `p` in `server`'s window (moving it from another replica's); false, changing
  /// nothing, when that window is full.
  bool AcquireSlotLocked(Pending& p, const transport::Guid128& server);
  /// One more call in flight to `server`, if its window has room.
  bool TakePlaceLocked(const transport::Guid128& server);
  /// Gives back p's places (its target's and its hedge copy's); wakes the drain if calls wait.
  void ReleaseSlotsLocked(Pending& p);
  void ReleaseOneLocked(const transport::Guid128& server);
  /// Queues `p` for the window; its replica is chosen again when it goes out.
  void QueueForWindowLocked(Pending& p, bool front);
  /// Executor: sends the calls waiting for the window, in order, while windows have room.
  void DrainWindow();
  /// TrySend for a call that no caller's thread waits to send (async, or sent by the executor):
  /// while throttled it joins the throttled queue, retried by the executor.
  /// Returns what became of it (kThrottled: it waits in the throttled queue).
  SendOutcome SendOrRetry(const std::shared_ptr<Pending>& p, bool from_drain = false);
  void QueueThrottled(std::uint64_t seq);
  void RetryThrottled();
  /// Completes `seq` (if still pending) with `error`, never inside the call that started it.
  void FailUnsendable(std::uint64_t seq, const core::Error& error);
  /// Removes `seq` from the table; the caller then owns its completion.
  std::shared_ptr<Pending> Take(std::uint64_t seq);
  /// Completes `p` with `results` (merged with what was refused before sending).
  void Complete(Pending& p, Results results);
  void Expire(std::uint64_t seq);
  Results WaitSync(const std::shared_ptr<Pending>& p, bool direct);

  void OnReply(const framegraph_wire_Reply& reply, const transport::Guid128& server);
  /// Results of `reply` for `p`, each checked against its op.
  Results Checked(const Pending& p, const framegraph_wire_Reply& reply);

  // ---- replicas and failover ----
  /// Executor thread: the channel's writers follow the discovered replicas.
  void RefreshServers();
  /// Under mutex_: the replica a call should go to, avoiding `avoid` (and suspects) when another
  /// connected replica exists. False if there is no replica at all.
  bool PickTargetLocked(const transport::Guid128* avoid, transport::Guid128* target);
  /// How long a sent call waits for its reply before it is re-sent elsewhere.
  Clock::duration FailoverDelay() const;
  /// The call's failover time has come: re-send it to another replica (idempotent calls), or,
  /// for a call with a wait in it, check its replica with a ping.
  void FailoverDue(const std::shared_ptr<Pending>& p);
  /// `server` did not answer in time: calls stop going there, and every call in flight to it
  /// that is safe to repeat is re-sent to `to` (waits with their remaining timeout).
  void SuspectServer(const transport::Guid128& server);
  /// Re-sends `p` (same sequence number) to `to`. Any thread but a listener's. False when `to`'s
  /// window is full: p then waits for the window (at its front when `from_drain`).
  bool Resend(const std::shared_ptr<Pending>& p, const transport::Guid128& to, bool from_drain = false);
  /// Async calls' timer: the deadline, or (before it) the next failover check.
  void OnTimer(std::uint64_t seq);
  void HealthPing(const transport::Guid128& server);

  // ---- the probe (executor thread) ----
  void KickProbe();
  void ProbeStep();
  void OnProbeDone(const Results& results, const transport::Guid128& server);
  /// A pong that came after its probe ping's kProbePing (OnReply's thread).
  void OnLatePong(const transport::Guid128& server);
  /// Under mutex_: `server` becomes the preferred replica unless a known one is preferred already.
  /// True if it did.
  bool PreferIfNoneLocked(const transport::Guid128& server);
  void FlushUnsent();

  std::string TimeoutMessage(const Pending& p, Clock::time_point now) const;
  Results Fail(const core::Error& e, std::size_t n) const;

  const Options options_;
  std::atomic<std::uint64_t> next_seq_{1};
  /// Set by any reply; cleared by a timeout. While clear, calls wait for the probe.
  std::atomic<bool> confirmed_{false};
  std::atomic<std::int64_t> rtt_ewma_ns_{0};  // recent synchronous round trips, for the spin decision
  std::atomic<std::uint64_t> late_{0};
  std::atomic<std::uint64_t> throttled_sends_{0};
  std::atomic<std::uint64_t> mismatched_{0};
  std::atomic<std::uint64_t> failovers_{0};
  std::atomic<std::uint64_t> hedged_{0};
  std::atomic<std::uint64_t> window_waits_{0};
  std::atomic<int> max_in_flight_{0};
  std::atomic<std::int64_t> reply_rtt_ewma_ns_{0};  // recent round trips of any call, for FailoverDelay

  mutable std::mutex mutex_;  // everything below, down to the executor
  std::unordered_map<std::uint64_t, std::shared_ptr<Pending>> pending_;
  std::deque<std::uint64_t> unsent_;     // waiting for the probe, in call order
  std::deque<std::uint64_t> throttled_;  // refused by the throttled writer, retried in call order
  /// Places held in replicas' windows (a call's request, a hedged copy) per replica; entries at 0
  /// are erased, so this is empty whenever no call is in flight.
  std::unordered_map<transport::Guid128, int, transport::Guid128Hash> in_flight_;
  std::deque<std::uint64_t> window_waiting_;  // waiting for a place in a window, in call order
  bool drain_scheduled_ = false;              // DrainWindow is posted
  bool retry_scheduled_ = false;         // RetryThrottled is scheduled
  bool probing_ = false;              // a ProbeStep is posted or the probe is waiting for a match
  int pings_in_flight_ = 0;           // probe pings out (one per connected replica)
  /// Replicas with a request writer, in discovery order (RefreshServers).
  std::vector<transport::Guid128> servers_;
  /// Where calls go: the first replica to answer a probe ping, then whichever a failover moved to.
  transport::Guid128 preferred_{};
  bool have_preferred_ = false;
  /// Replicas that missed a failover deadline, until when they are avoided (or a reply from them).
  std::vector<std::pair<transport::Guid128, Clock::time_point>> suspects_;
  /// suspects_ is not empty (read without the lock on the reply path; exact under it).
  std::atomic<bool> have_suspects_{false};
  std::vector<transport::Guid128> health_pings_;  // replicas with a health ping out
  bool closing_ = false;
  /// closing_, readable without the lock: calls check it before they touch the channel, which
  /// Close deletes (a completion may start a call while Close waits for the reply listener).
  std::atomic<bool> closing_flag_{false};

  Executor executor_;  // before channel_: the channel's matched callback posts to it
  std::atomic<bool> ready_{false};  // channel_ is set
  std::unique_ptr<transport::ClientChannel> channel_;
};

}  // namespace framegraph::client::internal
