#pragma once

// The load run's transform publisher: the trajectory's links (trajectory.h), every frame at
// --publish-hz, through a framegraph::client::Broadcaster on the control client's participant.
#include <atomic>
#include <cstdint>
#include <thread>

#include "framegraph/client/broadcaster.h"
#include "framegraph/client/client.h"
#include "options.h"

namespace framegraph::load {

using client::Broadcaster;
using client::BroadcasterQos;
using client::Client;
using client::MakeSet;

class LoadPublisher {
 public:
  /// RELIABLE and, by default (--publisher-history 0), KEEP_ALL with up to 10 s of blocking, so
  /// a server that falls behind flow-controls the publisher instead of the writer history
  /// silently overwriting unacknowledged samples (tf2_ros's KEEP_LAST 100, --publisher-history
  /// 100, is what a slow reader sees as loss). Throws like Broadcaster's constructor.
  LoadPublisher(const Options& o, Client& client);
  ~LoadPublisher();
  LoadPublisher(const LoadPublisher&) = delete;
  LoadPublisher& operator=(const LoadPublisher&) = delete;

  /// Publishes from o.t0_ns on, each tick at its own stamp's wall time, until Stop.
  void Start();
  void Stop();
  bool Matched() const { return broadcaster_.Matched(); }

  /// Seconds from the first to the last write.
  double active_s() const { return static_cast<double>(last_ns_.load() - first_ns_.load()) * 1e-9; }
  std::uint64_t sent() const { return sent_.load(); }  // transforms in successful writes
  std::uint64_t samples() const { return samples_.load(); }
  std::uint64_t ticks() const { return ticks_.load(); }
  /// Ticks that started more than a period late (the publisher could not keep its rate).
  std::uint64_t late_ticks() const { return late_ticks_.load(); }
  std::uint64_t send_errors() const { return send_errors_.load(); }  // transforms in failed writes

 private:
  void Run();

  const Options& o_;
  Broadcaster broadcaster_;
  std::atomic<std::int64_t> first_ns_{0}, last_ns_{0};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> sent_{0}, samples_{0}, ticks_{0}, late_ticks_{0}, send_errors_{0};
  std::thread thread_;
};

}  // namespace framegraph::load
