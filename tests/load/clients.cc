#include "clients.h"

#include <chrono>
#include <thread>
#include <utility>

#include "clock.h"

namespace framegraph::load {

ClientOptions MakeClientOptions(const Options& o) {
  ClientOptions c;
  c.domain_id = o.domain;
  c.cyclone_config = o.cyclone_config;
  c.default_timeout = std::chrono::milliseconds(o.timeout_ms);
  if (o.spin_us >= 0) c.spin = std::chrono::microseconds(o.spin_us);
  c.via = client::ParseVia(o.via).value_or(client::Via::kDds);
  return c;
}

ClientRunner::ClientRunner(const Options& o, int index, Client& client)
    : o_(o),
      client_(client),
      traj_(o.frames, o.depth, o.t0_ns),
      period_ns_(static_cast<std::int64_t>(1e9 / o.publish_hz)),
      maker_(o.mix, o.batch_size, period_ns_, traj_, o.seed * 1000003u + static_cast<std::uint64_t>(index)) {}

ClientResult ClientRunner::RunPhase(const Phase& phase) {
  ClientResult out;
  out.latency_ns.reserve(phase.max_requests > 0 ? static_cast<std::size_t>(phase.max_requests) : 1 << 16);
  // The client's own counters grow over its life: the phase gets their growth.
  const std::uint64_t foreign0 = client_.foreign_replies(), late0 = client_.late_replies(),
                      throttled0 = client_.throttled_sends();
  std::this_thread::sleep_until(SteadyAt(phase.start_ns));
  if (o_.api == Api::kCallback) {
    RunCallback(phase, &out);
  } else {
    RunSync(phase, &out);
  }
  out.counts.foreign = CounterDelta(foreign0, client_.foreign_replies()).value_or(0);
  out.counts.late = CounterDelta(late0, client_.late_replies()).value_or(0);
  out.counts.throttled = CounterDelta(throttled0, client_.throttled_sends()).value_or(0);
  return out;
}

void ClientRunner::RunSync(const Phase& phase, ClientResult* out) {
  std::vector<core::ServiceOp> ops;
  std::vector<Expectation> ex;
  const double interval_ns = o_.rate_hz > 0 ? 1e9 / o_.rate_hz : 0;
  for (std::int64_t k = 0;; ++k) {
    if (phase.max_requests > 0 && k >= phase.max_requests) break;
    if (interval_ns > 0) {
      const auto at = phase.start_ns + static_cast<std::int64_t>(interval_ns * static_cast<double>(k));
      if (at >= phase.end_ns) break;
      std::this_thread::sleep_until(SteadyAt(at));
    }
    const std::int64_t t_send = SteadyNs();
    if (phase.max_requests <= 0 && t_send >= phase.end_ns) break;
    maker_.Make(SystemNs(), &ops, &ex);
    std::vector<core::ServiceResult> results = client_.Call(std::move(ops), std::chrono::milliseconds(o_.timeout_ms));
    Record(traj_, period_ns_, ex, results, t_send, SteadyNs(), out);
    ops.clear();
  }
}

void ClientRunner::RunCallback(const Phase& phase, ClientResult* out) {
  std::unique_lock lock(mutex_);
  phase_ = phase;
  out_ = out;
  sent_ = 0;
  for (int i = 0; i < o_.pipeline; ++i) {
    if (!SendNextLocked(lock)) break;
  }
  done_cv_.wait(lock, [this] { return in_flight_ == 0; });
  out_ = nullptr;
}

bool ClientRunner::SendNextLocked(std::unique_lock<std::mutex>& lock) {
  if (phase_.max_requests > 0 && sent_ >= phase_.max_requests) return false;
  const std::int64_t t_send = SteadyNs();
  if (phase_.max_requests <= 0 && t_send >= phase_.end_ns) return false;
  std::vector<core::ServiceOp> ops;
  std::vector<Expectation> ex;
  maker_.Make(SystemNs(), &ops, &ex);
  ++sent_;
  ++in_flight_;
  lock.unlock();
  client_.CallAsync(std::move(ops), std::chrono::milliseconds(o_.timeout_ms),
                    [this, ex = std::move(ex), t_send](std::vector<core::ServiceResult> results) {
                      OnDone(ex, results, t_send);
                    });
  lock.lock();
  return true;
}

void ClientRunner::OnDone(const std::vector<Expectation>& ex, const std::vector<core::ServiceResult>& results,
                          std::int64_t t_send) {
  const std::int64_t t_reply = SteadyNs();
  std::unique_lock lock(mutex_);
  Record(traj_, period_ns_, ex, results, t_send, t_reply, out_);
  --in_flight_;
  SendNextLocked(lock);
  if (in_flight_ == 0) done_cv_.notify_all();
}

}  // namespace framegraph::load
